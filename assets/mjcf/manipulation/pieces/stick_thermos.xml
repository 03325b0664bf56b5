<!-- Stick and thermos (stick-push / stick-pull): a free stick (half 0.12 x 0.01 x 0.01 along x,
     grasped 0.06 from its -x end) ending at +x in a crossbar (half-length 0.06 along y), and a
     free thermos (cylinder r 0.03, half-height 0.06). -->
<mujoco>
  <body name="stick" pos="-0.1 0.6 0.01">
    <freejoint name="stick_joint"/>
    <geom type="box" pos="0.06 0 0" size="0.12 0.01 0.01" mass="0.05" class="object" material="table"/>
    <geom type="box" pos="0.18 0 0" size="0.008 0.06 0.01" mass="0.01" class="object" material="handle"/>
  </body>
  <body name="obj" pos="0.1 0.6 0.06">
    <freejoint name="obj_joint"/>
    <geom name="obj_geom" type="cylinder" size="0.03 0.06" mass="0.3" class="object" rgba=".3 .6 .4 1"/>
  </body>
</mujoco>
