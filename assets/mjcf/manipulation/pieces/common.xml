<!-- Shared top-level sections of every manipulation scene: solver options, defaults, materials,
     the mocap weld and the two finger actuators. Included at the top of each task scene. -->
<mujoco>
  <compiler angle="radian" inertiafromgeom="true" autolimits="true"/>
  <option timestep="0.0025" solver="Newton" cone="elliptic" iterations="50" tolerance="1e-10">
    <!-- Several contact points per convex pair, so a puck rests flat instead of wobbling on one. -->
    <flag multiccd="enable"/>
  </option>
  <!-- Constraint and contact capacity. mjData holds an njmax x njmax matrix (MuJoCo 2.2), so
       njmax 800 cost 8.4 MB per instance and 500 instances (an MT50 evaluation wave) 4.2 GB of page
       faults. Every task's expert and random rollouts use at most 86 constraint rows and 20
       contacts (tests/manipulation: CapacityHasMargin); an overflow ends the episode with a warning
       instead of dropping constraints silently (MjEnv::StateIsSane). -->
  <size njmax="300" nconmax="80"/>
  <visual>
    <global offwidth="640" offheight="480"/>
    <quality shadowsize="2048"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5"/>
  </visual>
  <default>
    <geom condim="3" friction="1 0.005 0.0001" solref="0.01 1" solimp="0.95 0.99 0.001"/>
    <!-- Static or jointed fixtures: collide with the hand and free objects, never with each other. -->
    <default class="fixture">
      <geom contype="2" conaffinity="1" material="fixture"/>
    </default>
    <!-- Free objects (puck, peg, mug, ...): collide with everything. -->
    <default class="object">
      <geom contype="1" conaffinity="3" material="object" friction="1 0.1 0.002" condim="4"/>
    </default>
    <default class="pad">
      <geom contype="1" conaffinity="1" friction="2 0.1 0.002" condim="4" material="pad"/>
    </default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1"/>
    </default>
  </default>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1=".25 .3 .35" rgb2=".2 .24 .28" width="512" height="512"/>
    <texture name="sky" type="skybox" builtin="gradient" rgb1=".5 .6 .7" rgb2="0 0 0" width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="8 8"/>
    <material name="table" rgba=".62 .5 .36 1"/>
    <material name="fixture" rgba=".55 .58 .62 1" specular=".4"/>
    <material name="handle" rgba=".15 .15 .18 1"/>
    <material name="accent" rgba=".75 .2 .2 1"/>
    <material name="object" rgba=".2 .45 .8 1"/>
    <material name="hand" rgba=".8 .8 .82 1" specular=".6"/>
    <material name="pad" rgba=".2 .2 .2 1"/>
    <material name="goal" rgba=".1 .8 .2 .5"/>
  </asset>
  <equality>
    <!-- eq_data (anchor | relpos | relquat | torquescale) is also set explicitly at load time:
         MuJoCo 2.2.2 fills in the qpos0 offset when relpose is left out. -->
    <weld name="hand_weld" body1="mocap" body2="hand" relpose="0 0 0 1 0 0 0" solref="0.02 1"/>
  </equality>
  <actuator>
    <!-- Position servos whose ctrl -1..1 spans each finger's range (kp 3000, target = 0.0215 (ctrl +- 1)):
         unlike a servo saturated on its stops, a grasp then resists being dragged along the finger axis. -->
    <general name="r_close" joint="r_close" ctrllimited="true" ctrlrange="-1 1" forcelimited="true" forcerange="-150 150"
             gainprm="64.5" biastype="affine" biasprm="64.5 -3000 0"/>
    <general name="l_close" joint="l_close" ctrllimited="true" ctrlrange="-1 1" forcelimited="true" forcerange="-150 150"
             gainprm="64.5" biastype="affine" biasprm="-64.5 -3000 0"/>
  </actuator>
</mujoco>
