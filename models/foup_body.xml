<!-- FOUP (inside the hand unit) on the clamp spring-dampers: slide joints in X and Y (k4, b4 of Figure 3-1),
     classes clamp_x / clamp_y set by each scene. 4.0 kg: an empty 300 mm FOUP. -->
<mujoco>
  <body name="foup" pos="0 0 -0.245">
    <joint name="foup_clamp_x" class="clamp_x" type="slide" axis="1 0 0"/>
    <joint name="foup_clamp_y" class="clamp_y" type="slide" axis="0 1 0"/>
    <geom name="foup_shell" type="box" size="0.195 0.165 0.165" material="foup" mass="4.0"/>
    <site name="foup_accelerometer" pos="0 0 0"/>
  </body>
</mujoco>
