<!-- Box and lid (box-close): an open box (walls up to z = 0.123) placed under the goal, and a free
     lid (half 0.065 x 0.065 x 0.01) with a knob 3.5 cm above its centre to grasp. -->
<mujoco>
  <body name="box" pos="0 0.75 0">
    <geom type="box" pos="-0.055 0 0.0615" size="0.005 0.06 0.0615" class="fixture"/>
    <geom type="box" pos="0.055 0 0.0615" size="0.005 0.06 0.0615" class="fixture"/>
    <geom type="box" pos="0 -0.055 0.0615" size="0.05 0.005 0.0615" class="fixture"/>
    <geom type="box" pos="0 0.055 0.0615" size="0.05 0.005 0.0615" class="fixture"/>
  </body>
  <body name="obj" pos="0 0.52 0.01">
    <freejoint name="obj_joint"/>
    <geom name="lid" type="box" size="0.065 0.065 0.01" mass="0.2" class="object" rgba=".6 .4 .25 1"/>
    <geom name="knob" type="box" pos="0 0 0.035" size="0.02 0.015 0.025" mass="0.02" class="object" material="handle"/>
  </body>
</mujoco>
