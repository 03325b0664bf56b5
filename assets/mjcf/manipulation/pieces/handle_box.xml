<!-- Handle press/pull box: housing at the sampled position; a slider moving along z (range
     -0.1..0; a preloaded spring holds it up, switched off for the pull tasks) carries a bar handle along x, 7.5 cm in front of the housing (room for a finger).
     Site "handle" is at box + (0, -0.075, 0.17) at the top, 0.1 lower when pressed. -->
<mujoco>
  <body name="handlebox" pos="0 0.85 0">
    <geom type="box" pos="0 0.05 0.11" size="0.06 0.05 0.11" class="fixture"/>
    <body name="handle_link" pos="0 0 0">
      <joint name="handle_slide" type="slide" axis="0 0 1" limited="true" range="-0.1 0" damping="2" frictionloss="4" stiffness="100" springref="0.05"/>
      <geom type="box" pos="-0.045 -0.04 0.17" size="0.005 0.04 0.006" class="fixture" material="handle" mass="0.05"/>
      <geom type="box" pos="0.045 -0.04 0.17" size="0.005 0.04 0.006" class="fixture" material="handle" mass="0.05"/>
      <geom type="capsule" pos="0 -0.075 0.17" quat="0.7071 0 0.7071 0" size="0.008 0.05" class="fixture" material="accent" mass="0.1"/>
      <site name="handle" pos="0 -0.075 0.17" size="0.008" rgba="1 0 0 1" group="3"/>
    </body>
  </body>
</mujoco>
