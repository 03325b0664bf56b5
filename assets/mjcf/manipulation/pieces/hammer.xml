<!-- Hammer and nail: a free hammer (handle half 0.08 x 0.012 x 0.012 along x, head at +0.1 whose
     +y face strikes) and a nail box whose nail slides in along +y (range 0..0.05, friction holds
     it). Site "nail" is the nail head: (0.24, 0.74, 0.11) out, (0.24, 0.79, 0.11) fully in. -->
<mujoco>
  <body name="obj" pos="0 0.45 0.012">
    <freejoint name="obj_joint"/>
    <geom type="box" size="0.08 0.012 0.012" mass="0.05" class="object" material="table"/>
    <geom type="box" pos="0.1 0 0" size="0.02 0.04 0.012" mass="0.05" class="object" material="handle"/>
  </body>
  <body name="nailbox" pos="0.24 0.85 0">
    <geom type="box" pos="0 0 0.09" size="0.06 0.06 0.09" class="fixture"/>
    <body name="nail_link" pos="0 -0.11 0.11">
      <joint name="nail_slide" type="slide" axis="0 1 0" limited="true" range="0 0.05" damping="5" frictionloss="2"/>
      <geom type="cylinder" pos="0 0.03 0" quat="0.7071 0.7071 0 0" size="0.004 0.03" class="fixture" material="fixture" mass="0.01"/>
      <geom type="cylinder" pos="0 0.002 0" quat="0.7071 0.7071 0 0" size="0.015 0.002" class="fixture" material="accent" mass="0.01"/>
      <site name="nail" pos="0 0 0" size="0.006" rgba="1 0 0 1" group="3"/>
    </body>
  </body>
</mujoco>
