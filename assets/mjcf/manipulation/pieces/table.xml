<!-- The table: top at z = 0, centred at (0, 0.6), half-size 0.7 x 0.4. -->
<mujoco>
  <geom name="table" type="box" pos="0 0.6 -0.025" size="0.7 0.4 0.025" class="fixture" material="table"/>
</mujoco>
