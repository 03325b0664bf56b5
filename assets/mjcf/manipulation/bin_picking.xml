<!-- Scene bin_picking (composed from pieces/ by the manipulation scene loader). -->
<mujoco model="bin_picking">
  <include file="mjcf/manipulation/pieces/common.xml"/>
  <worldbody>
    <include file="mjcf/manipulation/pieces/arena.xml"/>
    <include file="mjcf/manipulation/pieces/table.xml"/>
    <include file="mjcf/manipulation/pieces/puck.xml"/>
    <include file="mjcf/manipulation/pieces/bins.xml"/>
  </worldbody>
</mujoco>
