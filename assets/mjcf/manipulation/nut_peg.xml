<!-- Scene nut_peg (composed from pieces/ by the manipulation scene loader). -->
<mujoco model="nut_peg">
  <include file="mjcf/manipulation/pieces/common.xml"/>
  <worldbody>
    <include file="mjcf/manipulation/pieces/arena.xml"/>
    <include file="mjcf/manipulation/pieces/table.xml"/>
    <include file="mjcf/manipulation/pieces/nut_peg.xml"/>
  </worldbody>
</mujoco>
