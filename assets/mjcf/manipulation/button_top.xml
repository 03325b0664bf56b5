<!-- Scene of task button_top (composed from pieces/ by the manipulation scene loader). -->
<mujoco model="button_top">
  <include file="mjcf/manipulation/pieces/common.xml"/>
  <worldbody>
    <include file="mjcf/manipulation/pieces/arena.xml"/>
    <include file="mjcf/manipulation/pieces/table.xml"/>
    <include file="mjcf/manipulation/pieces/button_top.xml"/>
  </worldbody>
</mujoco>
