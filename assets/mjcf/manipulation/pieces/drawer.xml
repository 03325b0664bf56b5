<!-- Drawer: a casing at the sampled position (drawer-open/-close) and a drawer sliding along y
     (range -0.16..0, damping 2) with a bar handle 7.5 cm in front of its face (room for a finger).
     Site "handle" is at drawer + (0, -0.2, 0.09) when closed. -->
<mujoco>
  <body name="drawer" pos="0 0.9 0">
    <geom type="box" pos="-0.11 -0.0075 0.08" size="0.01 0.1075 0.08" class="fixture"/>
    <geom type="box" pos="0.11 -0.0075 0.08" size="0.01 0.1075 0.08" class="fixture"/>
    <geom type="box" pos="0 -0.0075 0.165" size="0.12 0.1075 0.005" class="fixture"/>
    <geom type="box" pos="0 0.095 0.08" size="0.1 0.005 0.08" class="fixture"/>
    <geom type="box" pos="0 -0.0075 0.005" size="0.1 0.1075 0.005" class="fixture"/>
    <body name="drawer_link" pos="0 0 0">
      <joint name="drawer_slide" type="slide" axis="0 1 0" limited="true" range="-0.16 0" damping="2"/>
      <geom type="box" pos="0 -0.12 0.08" size="0.1 0.005 0.06" class="fixture" material="accent" mass="0.3"/>
      <geom type="box" pos="0 -0.02 0.03" size="0.095 0.095 0.005" class="visual" mass="0.1"/>
      <geom type="box" pos="-0.09 -0.02 0.06" size="0.005 0.095 0.03" class="visual" mass="0.05"/>
      <geom type="box" pos="0.09 -0.02 0.06" size="0.005 0.095 0.03" class="visual" mass="0.05"/>
      <geom type="box" pos="-0.05 -0.16 0.09" size="0.005 0.035 0.006" class="fixture" material="handle" mass="0.02"/>
      <geom type="box" pos="0.05 -0.16 0.09" size="0.005 0.035 0.006" class="fixture" material="handle" mass="0.02"/>
      <geom name="drawer_handle" type="capsule" pos="0 -0.2 0.09" quat="0.7071 0 0.7071 0" size="0.008 0.055" class="fixture" material="handle" mass="0.05"/>
      <site name="handle" pos="0 -0.2 0.09" size="0.008" rgba="1 0 0 1" group="3"/>
    </body>
  </body>
</mujoco>
