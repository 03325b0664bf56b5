<!-- Scene pick_out_of_hole (composed from pieces/ by the manipulation scene loader). -->
<mujoco model="pick_out_of_hole">
  <include file="mjcf/manipulation/pieces/common.xml"/>
  <worldbody>
    <include file="mjcf/manipulation/pieces/arena.xml"/>
    <include file="mjcf/manipulation/pieces/table_hole_pick.xml"/>
    <include file="mjcf/manipulation/pieces/puck.xml"/>
  </worldbody>
</mujoco>
