<!-- Scene sweep_into (composed from pieces/ by the manipulation scene loader). -->
<mujoco model="sweep_into">
  <include file="mjcf/manipulation/pieces/common.xml"/>
  <worldbody>
    <include file="mjcf/manipulation/pieces/arena.xml"/>
    <include file="mjcf/manipulation/pieces/table_hole_sweep.xml"/>
    <include file="mjcf/manipulation/pieces/puck.xml"/>
  </worldbody>
</mujoco>
