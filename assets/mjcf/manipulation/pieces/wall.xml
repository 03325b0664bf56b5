<!-- A wall between the puck and goal boxes: y = 0.75, top at z = 0.12, x from -0.2 to 0.2. -->
<mujoco>
  <body name="wall" pos="0 0.75 0.06">
    <geom type="box" size="0.2 0.01 0.06" class="fixture" rgba=".7 .4 .3 1"/>
  </body>
</mujoco>
