<!-- Faucet: a base column at the sampled position and a handle arm turning about z (range
     -pi/2..pi/2, damping 1) 0.125 above the table; the arm points to -y with a vertical knob at its
     end. Site "handle" (the knob) is at faucet + (0, -0.175, 0.125) at q = 0; +pi/2 brings it to
     faucet + (0.175, 0, 0.125), -pi/2 to faucet + (-0.175, 0, 0.125). -->
<mujoco>
  <body name="faucet" pos="0 0.8 0">
    <geom type="cylinder" pos="0 0 0.055" size="0.03 0.055" class="fixture"/>
    <body name="faucet_link" pos="0 0 0.125">
      <joint name="faucet_hinge" type="hinge" axis="0 0 1" limited="true" range="-1.5708 1.5708" damping="1"/>
      <geom type="cylinder" pos="0 0 0" size="0.035 0.015" class="fixture" material="accent" mass="0.1"/>
      <geom type="capsule" fromto="0 0 0 0 -0.165 0" size="0.01" class="fixture" material="accent" mass="0.05"/>
      <geom type="capsule" fromto="0 -0.175 -0.025 0 -0.175 0.025" size="0.012" class="fixture" material="handle" mass="0.02"/>
      <site name="handle" pos="0 -0.175 0" size="0.008" rgba="1 0 0 1" group="3"/>
    </body>
  </body>
</mujoco>
