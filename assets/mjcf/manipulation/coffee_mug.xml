<!-- Scene coffee_mug (composed from pieces/ by the manipulation scene loader). -->
<mujoco model="coffee_mug">
  <include file="mjcf/manipulation/pieces/common.xml"/>
  <worldbody>
    <include file="mjcf/manipulation/pieces/arena.xml"/>
    <include file="mjcf/manipulation/pieces/table.xml"/>
    <include file="mjcf/manipulation/pieces/mug.xml"/>
    <include file="mjcf/manipulation/pieces/coffee_machine.xml"/>
  </worldbody>
</mujoco>
