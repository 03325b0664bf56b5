<!-- Door with a lock lever (door-lock / door-unlock): a fixed door panel centred at the sampled
     position (z = 0.15 is its centre) and a lever (length 0.1) hinged about y on a hub 6 cm in
     front of it at door + (0, -0.06, 0.08); q = 0 points the lever to +x (unlocked), q = pi/2
     hangs it down (locked). Site "handle" is the lever tip. Friction holds the lever in place. -->
<mujoco>
  <body name="lockdoor" pos="0 0.82 0.15">
    <geom type="box" pos="0 0 0" size="0.15 0.01 0.15" class="fixture" material="accent"/>
    <geom type="cylinder" pos="0 -0.035 0.08" quat="0.7071 0.7071 0 0" size="0.012 0.025" class="fixture"/>
    <body name="lock_link" pos="0 -0.06 0.08">
      <joint name="lock_hinge" type="hinge" axis="0 1 0" limited="true" range="0 1.5708" damping="0.2" frictionloss="0.3"/>
      <geom type="capsule" fromto="0 0 0 0.1 0 0" size="0.008" class="fixture" material="handle" mass="0.03"/>
      <geom type="sphere" pos="0.1 0 0" size="0.015" class="fixture" material="handle" mass="0.01"/>
      <site name="handle" pos="0.1 0 0" size="0.008" rgba="1 0 0 1" group="3"/>
    </body>
  </body>
</mujoco>
