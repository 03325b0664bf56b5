<!-- Scene of task peg_insert (composed from pieces/ by the manipulation scene loader). -->
<mujoco model="peg_insert">
  <include file="mjcf/manipulation/pieces/common.xml"/>
  <worldbody>
    <include file="mjcf/manipulation/pieces/arena.xml"/>
    <include file="mjcf/manipulation/pieces/table.xml"/>
    <include file="mjcf/manipulation/pieces/peg_box.xml"/>
  </worldbody>
</mujoco>
