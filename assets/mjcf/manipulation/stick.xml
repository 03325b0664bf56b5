<!-- Scene stick (composed from pieces/ by the manipulation scene loader). -->
<mujoco model="stick">
  <include file="mjcf/manipulation/pieces/common.xml"/>
  <worldbody>
    <include file="mjcf/manipulation/pieces/arena.xml"/>
    <include file="mjcf/manipulation/pieces/table.xml"/>
    <include file="mjcf/manipulation/pieces/stick_thermos.xml"/>
  </worldbody>
</mujoco>
