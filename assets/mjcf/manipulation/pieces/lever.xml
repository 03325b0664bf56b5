<!-- Lever: a column at the sampled position and an arm (length 0.2) hinged about x at
     lever + (0, 0, 0.25), pointing to -y at q = 0 (its rest stop); positive angles lift it
     (range 0..pi/3). Site "handle" is the arm tip: lever + (0, -0.2, 0.25) at rest and
     lever + (0, -0.1, 0.423) at pi/3. -->
<mujoco>
  <body name="lever" pos="0 0.75 0">
    <geom type="box" pos="0 0.03 0.13" size="0.03 0.03 0.13" class="fixture"/>
    <body name="lever_link" pos="0 0 0.25">
      <joint name="lever_hinge" type="hinge" axis="-1 0 0" limited="true" range="0 1.0472" damping="0.5"/>
      <geom type="capsule" fromto="0 0 0 0 -0.2 0" size="0.01" class="fixture" material="accent" mass="0.1"/>
      <geom type="sphere" pos="0 -0.2 0" size="0.018" class="fixture" material="handle" mass="0.02"/>
      <site name="handle" pos="0 -0.2 0" size="0.008" rgba="1 0 0 1" group="3"/>
    </body>
  </body>
</mujoco>
