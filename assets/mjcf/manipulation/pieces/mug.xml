<!-- A mug (coffee-push/-pull): cylinder r 0.03, half-height 0.04, with a handle, free joint. -->
<mujoco>
  <body name="obj" pos="0 0.6 0.04">
    <freejoint name="obj_joint"/>
    <geom name="obj_geom" type="cylinder" size="0.03 0.04" mass="0.2" class="object" rgba=".9 .9 .95 1"/>
    <geom type="box" pos="0.04 0 0" size="0.01 0.006 0.025" class="visual" rgba=".9 .9 .95 1"/>
  </body>
</mujoco>
