<!-- Scene lock_door (composed from pieces/ by the manipulation scene loader). -->
<mujoco model="lock_door">
  <include file="mjcf/manipulation/pieces/common.xml"/>
  <worldbody>
    <include file="mjcf/manipulation/pieces/arena.xml"/>
    <include file="mjcf/manipulation/pieces/table.xml"/>
    <include file="mjcf/manipulation/pieces/lock_door.xml"/>
  </worldbody>
</mujoco>
