<!-- Plate cabinet: a low three-sided frame (3 cm walls) open towards -y, origin at its centre. -->
<mujoco>
  <body name="cabinet" pos="0 0.85 0">
    <geom type="box" pos="-0.085 0 0.015" size="0.005 0.085 0.015" class="fixture"/>
    <geom type="box" pos="0.085 0 0.015" size="0.005 0.085 0.015" class="fixture"/>
    <geom type="box" pos="0 0.085 0.015" size="0.09 0.005 0.015" class="fixture"/>
  </body>
</mujoco>
