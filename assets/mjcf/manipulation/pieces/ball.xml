<!-- A ball (soccer, basketball): sphere r 0.026, mass 0.1, free joint. -->
<mujoco>
  <body name="obj" pos="0 0.6 0.026">
    <freejoint name="obj_joint"/>
    <geom name="obj_geom" type="sphere" size="0.026" mass="0.1" class="object" rgba=".9 .5 .1 1"/>
  </body>
</mujoco>
