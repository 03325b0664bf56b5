<!-- Sliding window: frame at the sampled position (z = pane centre), pane sliding along +x
     (range 0..0.2, damping 2) with a vertical bar handle 6 cm in front of it. Site "handle" is at
     window + (0, -0.06, 0) when closed (q = 0) and window + (0.2, -0.06, 0) when open. -->
<mujoco>
  <body name="window" pos="0 0.8 0.16">
    <geom type="box" pos="-0.13 0.03 0" size="0.01 0.01 0.16" class="fixture"/>
    <geom type="box" pos="0.33 0.03 0" size="0.01 0.01 0.16" class="fixture"/>
    <geom type="box" pos="0.1 0.03 0.15" size="0.24 0.01 0.01" class="fixture"/>
    <geom type="box" pos="0.1 0.03 -0.15" size="0.24 0.01 0.01" class="fixture"/>
    <geom type="box" pos="0.23 0.01 0" size="0.1 0.005 0.14" class="visual" rgba=".7 .85 .95 .5"/>
    <body name="window_link" pos="0 0 0">
      <joint name="window_slide" type="slide" axis="1 0 0" limited="true" range="0 0.2" damping="2"/>
      <geom type="box" pos="0 0 0" size="0.11 0.006 0.14" class="fixture" rgba=".6 .8 .95 .6" mass="0.5"/>
      <geom type="box" pos="0 -0.035 0.05" size="0.005 0.03 0.005" class="fixture" material="handle" mass="0.02"/>
      <geom type="box" pos="0 -0.035 -0.05" size="0.005 0.03 0.005" class="fixture" material="handle" mass="0.02"/>
      <geom name="window_handle" type="capsule" pos="0 -0.06 0" size="0.01 0.06" class="fixture" material="handle" mass="0.05"/>
      <site name="handle" pos="0 -0.06 0" size="0.008" rgba="1 0 0 1" group="3"/>
    </body>
  </body>
</mujoco>
