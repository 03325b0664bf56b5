<!-- A low wall in front of a button box (moves with it): 15 cm in front, top at z = 0.1. -->
<mujoco>
  <body name="button_wall" pos="0 0.7 0.05">
    <geom type="box" size="0.12 0.01 0.05" class="fixture" rgba=".7 .4 .3 1"/>
  </body>
</mujoco>
