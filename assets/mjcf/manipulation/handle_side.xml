<!-- Scene handle_side (composed from pieces/ by the manipulation scene loader). -->
<mujoco model="handle_side">
  <include file="mjcf/manipulation/pieces/common.xml"/>
  <worldbody>
    <include file="mjcf/manipulation/pieces/arena.xml"/>
    <include file="mjcf/manipulation/pieces/table.xml"/>
    <include file="mjcf/manipulation/pieces/handle_side.xml"/>
  </worldbody>
</mujoco>
