<!-- Nut and peg (assembly/disassemble): a square ring nut (hole half 0.025, 2 cm thick) with a
     handle along +x (grasp point nut + (0.09, 0, 0)), and a peg (r 0.012, 0.12 high) on a collar
     (r 0.03, 0.04 high) that a seated nut rests on (nut centre 0.05 above the table). -->
<mujoco>
  <body name="obj" pos="0 0.6 0.01">
    <freejoint name="obj_joint"/>
    <geom type="box" pos="0 -0.0325 0" size="0.04 0.0075 0.01" mass="0.03" class="object"/>
    <geom type="box" pos="0 0.0325 0" size="0.04 0.0075 0.01" mass="0.03" class="object"/>
    <geom type="box" pos="-0.0325 0 0" size="0.0075 0.025 0.01" mass="0.03" class="object"/>
    <geom type="box" pos="0.0325 0 0" size="0.0075 0.025 0.01" mass="0.03" class="object"/>
    <geom type="box" pos="0.08 0 0" size="0.04 0.01 0.01" mass="0.03" class="object" material="handle"/>
  </body>
  <body name="peg" pos="0 0.8 0">
    <geom type="cylinder" pos="0 0 0.02" size="0.03 0.02" class="fixture"/>
    <geom type="cylinder" pos="0 0 0.06" size="0.012 0.06" class="fixture" material="accent"/>
  </body>
</mujoco>
