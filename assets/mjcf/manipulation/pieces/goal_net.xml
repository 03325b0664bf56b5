<!-- Soccer goal placed at the goal: mouth at its origin facing -y, net box behind it. -->
<mujoco>
  <body name="net" pos="0 0.85 0">
    <geom type="box" pos="-0.1 0.04 0.05" size="0.006 0.05 0.05" class="fixture"/>
    <geom type="box" pos="0.1 0.04 0.05" size="0.006 0.05 0.05" class="fixture"/>
    <geom type="box" pos="0 0.09 0.05" size="0.1 0.006 0.05" class="fixture"/>
    <geom type="box" pos="0 0.04 0.104" size="0.106 0.056 0.004" class="visual" rgba=".9 .9 .9 .4"/>
  </body>
</mujoco>
