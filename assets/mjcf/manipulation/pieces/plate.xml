<!-- A plate (plate-slide tasks): flat cylinder r 0.035, half-height 0.012, free joint. -->
<mujoco>
  <body name="obj" pos="0 0.6 0.012">
    <freejoint name="obj_joint"/>
    <geom name="obj_geom" type="cylinder" size="0.035 0.012" mass="0.2" class="object" rgba=".85 .85 .8 1"/>
  </body>
</mujoco>
