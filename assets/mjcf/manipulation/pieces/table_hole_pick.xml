<!-- Table (top z = 0, centred at (0, 0.6)) with a 0.08 x 0.14 hole at (0.0, 0.75), 0.06 deep: pick-out-of-hole. -->
<mujoco>
  <geom name="table0" type="box" pos="-0.3700 0.6000 -0.025" size="0.3300 0.4000 0.025" class="fixture" material="table"/>
  <geom name="table1" type="box" pos="0.3700 0.6000 -0.025" size="0.3300 0.4000 0.025" class="fixture" material="table"/>
  <geom name="table2" type="box" pos="0.0000 0.4400 -0.025" size="0.0400 0.2400 0.025" class="fixture" material="table"/>
  <geom name="table3" type="box" pos="0.0000 0.9100 -0.025" size="0.0400 0.0900 0.025" class="fixture" material="table"/>
  <geom name="hole_floor" type="box" pos="0.0 0.75 -0.0650" size="0.04 0.07 0.005" class="fixture"/>
  <geom name="hole_wall0" type="box" pos="-0.0450 0.7500 -0.0300" size="0.0050 0.0700 0.0300" class="fixture" rgba=".3 .25 .2 1"/>
  <geom name="hole_wall1" type="box" pos="0.0450 0.7500 -0.0300" size="0.0050 0.0700 0.0300" class="fixture" rgba=".3 .25 .2 1"/>
  <geom name="hole_wall2" type="box" pos="0.0000 0.6750 -0.0300" size="0.0400 0.0050 0.0300" class="fixture" rgba=".3 .25 .2 1"/>
  <geom name="hole_wall3" type="box" pos="0.0000 0.8250 -0.0300" size="0.0400 0.0050 0.0300" class="fixture" rgba=".3 .25 .2 1"/>
</mujoco>
