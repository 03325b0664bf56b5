<!-- Scene hammer (composed from pieces/ by the manipulation scene loader). -->
<mujoco model="hammer">
  <include file="mjcf/manipulation/pieces/common.xml"/>
  <worldbody>
    <include file="mjcf/manipulation/pieces/arena.xml"/>
    <include file="mjcf/manipulation/pieces/table.xml"/>
    <include file="mjcf/manipulation/pieces/hammer.xml"/>
  </worldbody>
</mujoco>
