<!-- Table (top z = 0, centred at (0, 0.6)) with a 0.07 x 0.07 hole at (0.0, 0.84), 0.04 deep: sweep-into. -->
<mujoco>
  <geom name="table0" type="box" pos="-0.3675 0.6000 -0.025" size="0.3325 0.4000 0.025" class="fixture" material="table"/>
  <geom name="table1" type="box" pos="0.3675 0.6000 -0.025" size="0.3325 0.4000 0.025" class="fixture" material="table"/>
  <geom name="table2" type="box" pos="0.0000 0.5025 -0.025" size="0.0350 0.3025 0.025" class="fixture" material="table"/>
  <geom name="table3" type="box" pos="0.0000 0.9375 -0.025" size="0.0350 0.0625 0.025" class="fixture" material="table"/>
  <geom name="hole_floor" type="box" pos="0.0 0.84 -0.0450" size="0.035 0.035 0.005" class="fixture"/>
  <geom name="hole_wall0" type="box" pos="-0.0400 0.8400 -0.0200" size="0.0050 0.0350 0.0200" class="fixture" rgba=".3 .25 .2 1"/>
  <geom name="hole_wall1" type="box" pos="0.0400 0.8400 -0.0200" size="0.0050 0.0350 0.0200" class="fixture" rgba=".3 .25 .2 1"/>
  <geom name="hole_wall2" type="box" pos="0.0000 0.8000 -0.0200" size="0.0350 0.0050 0.0200" class="fixture" rgba=".3 .25 .2 1"/>
  <geom name="hole_wall3" type="box" pos="0.0000 0.8800 -0.0200" size="0.0350 0.0050 0.0200" class="fixture" rgba=".3 .25 .2 1"/>
</mujoco>
