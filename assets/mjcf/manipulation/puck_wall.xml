<!-- Scene of the puck wall tasks (composed from pieces/ by the manipulation scene loader). -->
<mujoco model="puck_wall">
  <include file="mjcf/manipulation/pieces/common.xml"/>
  <worldbody>
    <include file="mjcf/manipulation/pieces/arena.xml"/>
    <include file="mjcf/manipulation/pieces/table.xml"/>
    <include file="mjcf/manipulation/pieces/puck.xml"/>
    <include file="mjcf/manipulation/pieces/wall.xml"/>
  </worldbody>
</mujoco>
