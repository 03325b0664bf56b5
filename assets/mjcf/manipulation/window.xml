<!-- Scene of task window (composed from pieces/ by the manipulation scene loader). -->
<mujoco model="window">
  <include file="mjcf/manipulation/pieces/common.xml"/>
  <worldbody>
    <include file="mjcf/manipulation/pieces/arena.xml"/>
    <include file="mjcf/manipulation/pieces/table.xml"/>
    <include file="mjcf/manipulation/pieces/window.xml"/>
  </worldbody>
</mujoco>
