<!-- Control VCA Y moving mass (inside the hand unit): 1 kg magnet on a linear bearing along Y. -->
<mujoco>
  <body name="moving_mass_y" pos="-0.1 -0.05 0.09">
    <joint name="moving_mass_y" class="moving_mass" axis="0 1 0"/>
    <geom name="moving_mass_y" class="moving_mass" size="0.02 0.03 0.03"/>
  </body>
</mujoco>
