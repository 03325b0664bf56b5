<!-- Scene of task puck (composed from pieces/ by the manipulation scene loader). -->
<mujoco model="puck">
  <include file="mjcf/manipulation/pieces/common.xml"/>
  <worldbody>
    <include file="mjcf/manipulation/pieces/arena.xml"/>
    <include file="mjcf/manipulation/pieces/table.xml"/>
    <include file="mjcf/manipulation/pieces/puck.xml"/>
  </worldbody>
</mujoco>
