<!-- Basketball hoop placed at the goal's xy: pole and backboard behind a ring (an octagon of
     capsules, radius 0.075) whose centre is 0.28 above the table, i.e. at the goal. -->
<mujoco>
  <body name="hoop" pos="0 0.85 0">
    <geom type="cylinder" pos="0 0.12 0.18" size="0.012 0.18" class="fixture"/>
    <geom type="box" pos="0 0.09 0.33" size="0.12 0.006 0.08" class="fixture" rgba=".95 .95 .95 1"/>
    <geom type="capsule" fromto="0.0750 0.0000 0.28 0.0530 0.0530 0.28" size="0.006" class="fixture" material="accent"/>
    <geom type="capsule" fromto="0.0530 0.0530 0.28 0.0000 0.0750 0.28" size="0.006" class="fixture" material="accent"/>
    <geom type="capsule" fromto="0.0000 0.0750 0.28 -0.0530 0.0530 0.28" size="0.006" class="fixture" material="accent"/>
    <geom type="capsule" fromto="-0.0530 0.0530 0.28 -0.0750 0.0000 0.28" size="0.006" class="fixture" material="accent"/>
    <geom type="capsule" fromto="-0.0750 0.0000 0.28 -0.0530 -0.0530 0.28" size="0.006" class="fixture" material="accent"/>
    <geom type="capsule" fromto="-0.0530 -0.0530 0.28 -0.0000 -0.0750 0.28" size="0.006" class="fixture" material="accent"/>
    <geom type="capsule" fromto="-0.0000 -0.0750 0.28 0.0530 -0.0530 0.28" size="0.006" class="fixture" material="accent"/>
    <geom type="capsule" fromto="0.0530 -0.0530 0.28 0.0750 -0.0000 0.28" size="0.006" class="fixture" material="accent"/>
  </body>
</mujoco>
