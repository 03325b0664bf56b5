<!-- Scene button_front_wall (composed from pieces/ by the manipulation scene loader). -->
<mujoco model="button_front_wall">
  <include file="mjcf/manipulation/pieces/common.xml"/>
  <worldbody>
    <include file="mjcf/manipulation/pieces/arena.xml"/>
    <include file="mjcf/manipulation/pieces/table.xml"/>
    <include file="mjcf/manipulation/pieces/button_front.xml"/>
    <include file="mjcf/manipulation/pieces/button_wall.xml"/>
  </worldbody>
</mujoco>
