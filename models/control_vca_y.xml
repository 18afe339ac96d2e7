<!-- Control VCA Y drive (coil current in A, 6.8 N/A) and its linear encoder (stroke, m). -->
<mujoco>
  <actuator>
    <motor name="control_y" class="moving_mass" joint="moving_mass_y"/>
  </actuator>
  <sensor>
    <jointpos name="moving_mass_pos_y" joint="moving_mass_y"/>
  </sensor>
</mujoco>
