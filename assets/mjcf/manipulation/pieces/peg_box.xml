<!-- Peg and box of peg-insert-side: a free square peg (half-size 0.02, half-length 0.1, lying
     along x, tip site at its -x end) and a box whose hole (half-size 0.03) runs along x at
     box + (., 0, 0.13); its mouth faces +x at box + (0.06, 0, 0.13). -->
<mujoco>
  <body name="peg" pos="0.1 0.6 0.02">
    <freejoint name="peg_joint"/>
    <geom name="peg_geom" type="box" size="0.1 0.02 0.02" mass="0.3" class="object" rgba=".25 .7 .3 1"/>
    <site name="peg_tip" pos="-0.1 0 0" size="0.006" rgba="1 0 0 1" group="3"/>
  </body>
  <body name="box" pos="-0.3 0.6 0">
    <geom type="box" pos="0 0 0.05" size="0.06 0.08 0.05" class="fixture"/>
    <geom type="box" pos="0 0 0.205" size="0.06 0.08 0.045" class="fixture"/>
    <geom type="box" pos="0 0.055 0.13" size="0.06 0.025 0.03" class="fixture"/>
    <geom type="box" pos="0 -0.055 0.13" size="0.06 0.025 0.03" class="fixture"/>
    <geom type="box" pos="-0.07 0 0.13" size="0.01 0.08 0.08" class="fixture" material="accent"/>
    <site name="hole" pos="0.03 0 0.13" size="0.008" rgba="0 1 0 1" group="3"/>
  </body>
</mujoco>
