<!-- Scene faucet (composed from pieces/ by the manipulation scene loader). -->
<mujoco model="faucet">
  <include file="mjcf/manipulation/pieces/common.xml"/>
  <worldbody>
    <include file="mjcf/manipulation/pieces/arena.xml"/>
    <include file="mjcf/manipulation/pieces/table.xml"/>
    <include file="mjcf/manipulation/pieces/faucet.xml"/>
  </worldbody>
</mujoco>
