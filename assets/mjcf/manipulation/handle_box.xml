<!-- Scene handle_box (composed from pieces/ by the manipulation scene loader). -->
<mujoco model="handle_box">
  <include file="mjcf/manipulation/pieces/common.xml"/>
  <worldbody>
    <include file="mjcf/manipulation/pieces/arena.xml"/>
    <include file="mjcf/manipulation/pieces/table.xml"/>
    <include file="mjcf/manipulation/pieces/handle_box.xml"/>
  </worldbody>
</mujoco>
