<!-- Scene of task drawer (composed from pieces/ by the manipulation scene loader). -->
<mujoco model="drawer">
  <include file="mjcf/manipulation/pieces/common.xml"/>
  <worldbody>
    <include file="mjcf/manipulation/pieces/arena.xml"/>
    <include file="mjcf/manipulation/pieces/table.xml"/>
    <include file="mjcf/manipulation/pieces/drawer.xml"/>
  </worldbody>
</mujoco>
