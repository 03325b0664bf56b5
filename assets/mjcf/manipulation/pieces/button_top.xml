<!-- Top-down button box: housing top at the sampled position (z = 0.115), button sliding down
     (range -0.06..0) with a return spring. Site "button" is the button top: box + (0, 0, 0.06) at
     rest, box + (0, 0, 0) fully pressed. -->
<mujoco>
  <body name="buttonbox" pos="0 0.85 0.115">
    <geom type="box" pos="0 0 -0.0575" size="0.06 0.06 0.0575" class="fixture"/>
    <body name="button_link" pos="0 0 0">
      <joint name="button_slide" type="slide" axis="0 0 1" limited="true" range="-0.06 0" stiffness="20" springref="0" damping="1"/>
      <geom type="cylinder" pos="0 0 0.03" size="0.025 0.03" class="fixture" material="accent" mass="0.05"/>
      <site name="button" pos="0 0 0.06" size="0.008" rgba="1 0 0 1" group="3"/>
    </body>
  </body>
</mujoco>
