<!-- Scene plate_slide (composed from pieces/ by the manipulation scene loader). -->
<mujoco model="plate_slide">
  <include file="mjcf/manipulation/pieces/common.xml"/>
  <worldbody>
    <include file="mjcf/manipulation/pieces/arena.xml"/>
    <include file="mjcf/manipulation/pieces/table.xml"/>
    <include file="mjcf/manipulation/pieces/plate.xml"/>
    <include file="mjcf/manipulation/pieces/plate_cabinet.xml"/>
  </worldbody>
</mujoco>
