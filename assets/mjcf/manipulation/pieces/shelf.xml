<!-- Shelf placed under the goal's xy: a board whose top is 0.28 above the table (a puck resting
     on it has its centre at z = 0.3), four legs and a back panel. -->
<mujoco>
  <body name="shelf" pos="0 0.85 0">
    <geom type="box" pos="0 0 0.27" size="0.12 0.09 0.01" class="fixture" material="table"/>
    <geom type="box" pos="-0.11 -0.08 0.13" size="0.008 0.008 0.13" class="fixture"/>
    <geom type="box" pos="0.11 -0.08 0.13" size="0.008 0.008 0.13" class="fixture"/>
    <geom type="box" pos="-0.11 0.08 0.13" size="0.008 0.008 0.13" class="fixture"/>
    <geom type="box" pos="0.11 0.08 0.13" size="0.008 0.008 0.13" class="fixture"/>
    <geom type="box" pos="0 0.095 0.33" size="0.12 0.005 0.05" class="fixture"/>
  </body>
</mujoco>
