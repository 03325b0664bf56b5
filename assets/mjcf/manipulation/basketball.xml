<!-- Scene basketball (composed from pieces/ by the manipulation scene loader). -->
<mujoco model="basketball">
  <include file="mjcf/manipulation/pieces/common.xml"/>
  <worldbody>
    <include file="mjcf/manipulation/pieces/arena.xml"/>
    <include file="mjcf/manipulation/pieces/table.xml"/>
    <include file="mjcf/manipulation/pieces/ball.xml"/>
    <include file="mjcf/manipulation/pieces/hoop.xml"/>
  </worldbody>
</mujoco>
