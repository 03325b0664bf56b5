<!-- The puck of reach/push/pick-place: cylinder r 0.02, half-height 0.02, mass 0.75, free joint. -->
<mujoco>
  <body name="obj" pos="0 0.6 0.02">
    <freejoint name="obj_joint"/>
    <geom name="obj_geom" type="cylinder" size="0.02 0.02" mass="0.75" class="object"/>
  </body>
</mujoco>
