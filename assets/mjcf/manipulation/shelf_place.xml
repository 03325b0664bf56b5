<!-- Scene shelf_place (composed from pieces/ by the manipulation scene loader). -->
<mujoco model="shelf_place">
  <include file="mjcf/manipulation/pieces/common.xml"/>
  <worldbody>
    <include file="mjcf/manipulation/pieces/arena.xml"/>
    <include file="mjcf/manipulation/pieces/table.xml"/>
    <include file="mjcf/manipulation/pieces/puck.xml"/>
    <include file="mjcf/manipulation/pieces/shelf.xml"/>
  </worldbody>
</mujoco>
