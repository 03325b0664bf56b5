<!-- Table (top z = 0, centred at (0, 0.6)) with a 0.14 x 0.16 hole at (0.0, 0.84), 0.1 deep: hand-insert. -->
<mujoco>
  <geom name="table0" type="box" pos="-0.3850 0.6000 -0.025" size="0.3150 0.4000 0.025" class="fixture" material="table"/>
  <geom name="table1" type="box" pos="0.3850 0.6000 -0.025" size="0.3150 0.4000 0.025" class="fixture" material="table"/>
  <geom name="table2" type="box" pos="0.0000 0.4800 -0.025" size="0.0700 0.2800 0.025" class="fixture" material="table"/>
  <geom name="table3" type="box" pos="0.0000 0.9600 -0.025" size="0.0700 0.0400 0.025" class="fixture" material="table"/>
  <geom name="hole_floor" type="box" pos="0.0 0.84 -0.1050" size="0.07 0.08 0.005" class="fixture"/>
  <geom name="hole_wall0" type="box" pos="-0.0750 0.8400 -0.0500" size="0.0050 0.0800 0.0500" class="fixture" rgba=".3 .25 .2 1"/>
  <geom name="hole_wall1" type="box" pos="0.0750 0.8400 -0.0500" size="0.0050 0.0800 0.0500" class="fixture" rgba=".3 .25 .2 1"/>
  <geom name="hole_wall2" type="box" pos="0.0000 0.7550 -0.0500" size="0.0700 0.0050 0.0500" class="fixture" rgba=".3 .25 .2 1"/>
  <geom name="hole_wall3" type="box" pos="0.0000 0.9250 -0.0500" size="0.0700 0.0050 0.0500" class="fixture" rgba=".3 .25 .2 1"/>
</mujoco>
