<!-- Worldbody pieces shared by every scene: lights, cameras, floor, the mocap target and the hand (free body welded to the mocap) with two slide fingers.
     The tcp site (observation [0:3]) sits between the finger pads, 0.045 below the hand origin. -->
<mujoco>
  <light pos="0 0.4 2.5" dir="0 0.2 -1" diffuse=".6 .6 .6" castshadow="true"/>
  <!-- "track" is the camera harmodt envs render uses: a corner view of the workspace. -->
  <camera name="track" pos="0.75 0.1 0.7" xyaxes="0.655 0.756 0 -0.391 0.339 0.856"/>
  <camera name="front" pos="0 -0.45 0.7" xyaxes="1 0 0 0 0.6 0.8"/>
  <camera name="top" pos="0 0.65 1.6" xyaxes="1 0 0 0 1 0"/>
  <geom name="floor" type="plane" pos="0 0.6 -0.75" size="3 3 0.1" material="floor" class="visual"/>
  <geom name="table_base" type="box" pos="0 0.6 -0.4" size="0.6 0.3 0.35" class="visual" material="table"/>
  <body name="mocap" mocap="true" pos="0 0.6 0.2"/>
  <body name="hand" pos="0 0.6 0.2">
    <freejoint name="hand_root"/>
    <inertial pos="0 0 0.02" mass="1" diaginertia="0.004 0.004 0.004"/>
    <geom name="palm" type="box" pos="0 0 0.03" size="0.025 0.04 0.012" material="hand"/>
    <geom name="wrist" type="cylinder" pos="0 0 0.1" size="0.025 0.06" class="visual" material="hand"/>
    <site name="tcp" pos="0 0 -0.045" size="0.006" rgba="1 .8 0 1" group="3"/>
    <body name="rightclaw" pos="0 -0.055 0">
      <joint name="r_close" type="slide" axis="0 1 0" limited="true" range="0 0.043" damping="100" armature="1" solreflimit="0.005 1"/>
      <inertial pos="0 0 -0.02" mass="0.1" diaginertia="1e-4 1e-4 1e-4"/>
      <geom name="r_finger" type="box" pos="0 0 -0.01" size="0.01 0.005 0.035" material="hand"/>
      <geom name="rightpad" type="box" pos="0 0.007 -0.045" size="0.01 0.002 0.01" class="pad"/>
      <site name="rightEndEffector" pos="0 0.005 -0.045" size="0.004" group="3"/>
    </body>
    <body name="leftclaw" pos="0 0.055 0">
      <joint name="l_close" type="slide" axis="0 1 0" limited="true" range="-0.043 0" damping="100" armature="1" solreflimit="0.005 1"/>
      <inertial pos="0 0 -0.02" mass="0.1" diaginertia="1e-4 1e-4 1e-4"/>
      <geom name="l_finger" type="box" pos="0 0 -0.01" size="0.01 0.005 0.035" material="hand"/>
      <geom name="leftpad" type="box" pos="0 -0.007 -0.045" size="0.01 0.002 0.01" class="pad"/>
      <site name="leftEndEffector" pos="0 -0.005 -0.045" size="0.004" group="3"/>
    </body>
  </body>
  <site name="goal" pos="0 0.85 0.1" size="0.02" material="goal" group="2"/>
</mujoco>
