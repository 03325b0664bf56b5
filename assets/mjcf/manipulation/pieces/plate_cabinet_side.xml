<!-- Side plate cabinet: a low three-sided frame (3 cm walls) open towards +x. -->
<mujoco>
  <body name="cabinet" pos="-0.28 0.6 0">
    <geom type="box" pos="0 -0.085 0.015" size="0.085 0.005 0.015" class="fixture"/>
    <geom type="box" pos="0 0.085 0.015" size="0.085 0.005 0.015" class="fixture"/>
    <geom type="box" pos="-0.085 0 0.015" size="0.005 0.09 0.015" class="fixture"/>
  </body>
</mujoco>
