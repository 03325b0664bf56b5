<!-- Scene soccer (composed from pieces/ by the manipulation scene loader). -->
<mujoco model="soccer">
  <include file="mjcf/manipulation/pieces/common.xml"/>
  <worldbody>
    <include file="mjcf/manipulation/pieces/arena.xml"/>
    <include file="mjcf/manipulation/pieces/table.xml"/>
    <include file="mjcf/manipulation/pieces/ball.xml"/>
    <include file="mjcf/manipulation/pieces/goal_net.xml"/>
  </worldbody>
</mujoco>
