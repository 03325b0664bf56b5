<!-- Coffee machine: a (visual) base mat, back column and a head whose front button (site "button", at
     machine + (0, -0.12, 0.3)) slides in along +y (range -0.04..0 on axis -y, spring). The spout
     sits above machine + (0, -0.02, 0). -->
<mujoco>
  <body name="coffee_machine" pos="0 0.9 0">
    <geom type="box" pos="0 -0.02 0.001" size="0.1 0.1 0.001" class="visual" material="fixture"/>
    <geom type="box" pos="0 0.1 0.17" size="0.08 0.03 0.17" class="fixture" material="accent"/>
    <geom type="box" pos="0 0.0 0.3" size="0.08 0.1 0.04" class="fixture" material="accent"/>
    <geom type="cylinder" pos="0 -0.02 0.245" size="0.015 0.015" class="visual" material="handle"/>
    <body name="button_link" pos="0 -0.1 0.3">
      <joint name="button_slide" type="slide" axis="0 -1 0" limited="true" range="-0.04 0" stiffness="20" springref="0" damping="1"/>
      <geom type="cylinder" pos="0 -0.01 0" quat="0.7071 0.7071 0 0" size="0.02 0.01" class="fixture" material="handle" mass="0.05"/>
      <site name="button" pos="0 -0.02 0" size="0.008" rgba="1 0 0 1" group="3"/>
    </body>
  </body>
</mujoco>
