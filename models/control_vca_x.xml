<!-- Control VCA X drive (coil current in A, 6.8 N/A) and its linear encoder (stroke, m). -->
<mujoco>
  <actuator>
    <motor name="control_x" class="moving_mass" joint="moving_mass_x"/>
  </actuator>
  <sensor>
    <jointpos name="moving_mass_pos_x" joint="moving_mass_x"/>
  </sensor>
</mujoco>
