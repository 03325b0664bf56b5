<!-- Door: frame at the sampled position (z = 0.15 is the panel centre), panel hinged about z at
     door + (-0.153, 0, 0), range -2..0 (negative opens towards the robot), vertical bar handle
     7 cm in front of the panel. Site "handle" is at door + (0.047, -0.07, 0) when closed; at the
     hinge limit it is at x = door_x - 0.3. -->
<mujoco>
  <body name="door" pos="0 0.9 0.15">
    <geom type="box" pos="-0.175 0.01 0" size="0.012 0.03 0.15" class="fixture"/>
    <geom type="box" pos="0.115 0.01 0" size="0.012 0.03 0.15" class="fixture"/>
    <geom type="box" pos="-0.03 0.01 0.158" size="0.157 0.03 0.008" class="fixture"/>
    <body name="door_link" pos="-0.153 0 0">
      <joint name="door_hinge" type="hinge" axis="0 0 1" limited="true" range="-2 0" damping="1" armature="0.01"/>
      <geom type="box" pos="0.125 0 0" size="0.12 0.01 0.145" class="fixture" material="accent" mass="1"/>
      <geom type="box" pos="0.2 -0.04 0.045" size="0.006 0.03 0.006" class="fixture" material="handle" mass="0.02"/>
      <geom type="box" pos="0.2 -0.04 -0.045" size="0.006 0.03 0.006" class="fixture" material="handle" mass="0.02"/>
      <geom name="door_handle" type="capsule" pos="0.2 -0.07 0" size="0.01 0.05" class="fixture" material="handle" mass="0.05"/>
      <site name="handle" pos="0.2 -0.07 0" size="0.008" rgba="1 0 0 1" group="3"/>
    </body>
  </body>
</mujoco>
