<!-- Accelerometer inside the FOUP (testbed only: a production FOUP carries no sensor). -->
<mujoco>
  <sensor>
    <accelerometer name="foup_acc" site="foup_accelerometer"/>
  </sensor>
</mujoco>
