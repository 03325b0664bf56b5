<!-- Scene box_close (composed from pieces/ by the manipulation scene loader). -->
<mujoco model="box_close">
  <include file="mjcf/manipulation/pieces/common.xml"/>
  <worldbody>
    <include file="mjcf/manipulation/pieces/arena.xml"/>
    <include file="mjcf/manipulation/pieces/table.xml"/>
    <include file="mjcf/manipulation/pieces/lid_box.xml"/>
  </worldbody>
</mujoco>
