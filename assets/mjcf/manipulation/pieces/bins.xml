<!-- Two open bins (walls 4 cm high): bin_a around the puck's start box, bin_b around the goal box. -->
<mujoco>
  <body name="bin_a" pos="-0.12 0.7 0">
    <geom type="box" pos="-0.115 0 0.02" size="0.005 0.125 0.02" class="fixture"/>
    <geom type="box" pos="0.115 0 0.02" size="0.005 0.125 0.02" class="fixture"/>
    <geom type="box" pos="0 -0.12 0.02" size="0.11 0.005 0.02" class="fixture"/>
    <geom type="box" pos="0 0.12 0.02" size="0.11 0.005 0.02" class="fixture"/>
  </body>
  <body name="bin_b" pos="0.135 0.725 0">
    <geom type="box" pos="-0.065 0 0.02" size="0.005 0.105 0.02" class="fixture"/>
    <geom type="box" pos="0.065 0 0.02" size="0.005 0.105 0.02" class="fixture"/>
    <geom type="box" pos="0 -0.1 0.02" size="0.06 0.005 0.02" class="fixture"/>
    <geom type="box" pos="0 0.1 0.02" size="0.06 0.005 0.02" class="fixture"/>
  </body>
</mujoco>
