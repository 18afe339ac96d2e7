<!-- Hand unit (inside <body name="hand_unit">): free body hung by the hoist cables. 8.0 kg with the control
     VCA stators; with the 4.0 kg FOUP this is the thesis' 12 kg "hand unit and FOUP" (section 5.2). -->
<mujoco>
  <freejoint name="hand_unit"/>
  <geom name="hand_unit_chassis" type="box" size="0.25 0.2 0.06" material="hand_unit" mass="8.0"/>
  <!-- hoist cable grippers: radius 0.15 m (splayed in from the 0.20 m anchors) -->
  <site name="cable_1_bottom" pos="0 0.15 0.06"/>
  <site name="cable_2_bottom" pos="-0.129904 -0.075 0.06"/>
  <site name="cable_3_bottom" pos="0.129904 -0.075 0.06"/>
  <site name="hoist_gripper_x_hand_unit" pos="0.1 0 0.06"/>
  <site name="hoist_gripper_y_hand_unit" pos="0 0.1 0.06"/>
  <site name="stinger_x_hand_unit" pos="-0.25 0 0"/>
  <site name="stinger_y_hand_unit" pos="0 -0.2 0"/>
  <site name="hand_unit_accelerometer" pos="0.2 0.15 0.06"/>
</mujoco>
