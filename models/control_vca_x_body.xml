<!-- Control VCA X moving mass (inside the hand unit): 1 kg magnet on a linear bearing along X. -->
<mujoco>
  <body name="moving_mass_x" pos="0.05 0.1 0.09">
    <joint name="moving_mass_x" class="moving_mass" axis="1 0 0"/>
    <geom name="moving_mass_x" class="moving_mass" size="0.03 0.02 0.03"/>
  </body>
</mujoco>
