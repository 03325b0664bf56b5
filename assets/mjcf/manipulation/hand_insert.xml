<!-- Scene hand_insert (composed from pieces/ by the manipulation scene loader). -->
<mujoco model="hand_insert">
  <include file="mjcf/manipulation/pieces/common.xml"/>
  <worldbody>
    <include file="mjcf/manipulation/pieces/arena.xml"/>
    <include file="mjcf/manipulation/pieces/table_hole_insert.xml"/>
    <include file="mjcf/manipulation/pieces/puck.xml"/>
  </worldbody>
</mujoco>
