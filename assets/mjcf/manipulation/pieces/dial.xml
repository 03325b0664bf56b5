<!-- Dial: a disc (r 0.05, 4 cm high) turning about z at the sampled position (range 0..pi/2,
     damping 0.5) with a knob pin at radius 0.04. Site "handle" (the knob) is at
     dial + (0, -0.04, 0.07) at q = 0 and dial + (0.04, 0, 0.07) at q = pi/2. -->
<mujoco>
  <body name="dial" pos="0 0.75 0">
    <body name="dial_link" pos="0 0 0">
      <joint name="dial_hinge" type="hinge" axis="0 0 1" limited="true" range="0 1.5708" damping="0.5"/>
      <geom type="cylinder" pos="0 0 0.02" size="0.05 0.02" class="fixture" mass="0.2"/>
      <geom type="capsule" fromto="0 -0.04 0.04 0 -0.04 0.09" size="0.008" class="fixture" material="accent" mass="0.01"/>
      <site name="handle" pos="0 -0.04 0.07" size="0.008" rgba="1 0 0 1" group="3"/>
    </body>
  </body>
</mujoco>
