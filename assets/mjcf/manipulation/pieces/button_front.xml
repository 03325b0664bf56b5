<!-- Front button box: button centre at the sampled position (z = 0.115), facing -y, sliding into
     the housing along +y (joint range -0.06..0 on axis -y) with a return spring. Site "button"
     is the button face: box + (0, -0.06, 0) at rest, box + (0, 0, 0) fully pressed. -->
<mujoco>
  <body name="buttonbox" pos="0 0.85 0.115">
    <geom type="box" pos="0 0.05 -0.0375" size="0.06 0.05 0.0775" class="fixture"/>
    <body name="button_link" pos="0 0 0">
      <joint name="button_slide" type="slide" axis="0 -1 0" limited="true" range="-0.06 0" stiffness="20" springref="0" damping="1"/>
      <geom type="cylinder" pos="0 -0.03 0" quat="0.7071 0.7071 0 0" size="0.025 0.03" class="fixture" material="accent" mass="0.05"/>
      <site name="button" pos="0 -0.06 0" size="0.008" rgba="1 0 0 1" group="3"/>
    </body>
  </body>
</mujoco>
