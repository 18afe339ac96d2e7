<!-- Testbed frame (Figure 2-1): static posts, and the top of the frame as one body whose two slide joints
     are the first cantilever mode of the frame in X and Y (lumped M2, k2, b2 of Figure 3-1).
     Joint classes frame_x / frame_y and geom class frame_modal_mass are set by each scene (calibrated). -->
<mujoco>
  <worldbody>
    <geom name="post_1" type="box" size="0.02 0.02 0.64" pos="-0.35 -0.35 0.64" material="frame"/>
    <geom name="post_2" type="box" size="0.02 0.02 0.64" pos="0.35 -0.35 0.64" material="frame"/>
    <geom name="post_3" type="box" size="0.02 0.02 0.64" pos="-0.35 0.35 0.64" material="frame"/>
    <geom name="post_4" type="box" size="0.02 0.02 0.64" pos="0.35 0.35 0.64" material="frame"/>
    <body name="frame" pos="0 0 1.30">
      <joint name="frame_x" class="frame_x" type="slide" axis="1 0 0"/>
      <joint name="frame_y" class="frame_y" type="slide" axis="0 1 0"/>
      <geom name="frame_top" class="frame_modal_mass" type="box" size="0.37 0.37 0.02" pos="0 0 0.02"
            material="frame"/>
      <!-- hoist cable anchors: radius 0.20 m, 120 degrees apart (cable 1 on +Y) -->
      <site name="cable_1_top" pos="0 0.2 0"/>
      <site name="cable_2_top" pos="-0.173205 -0.1 0"/>
      <site name="cable_3_top" pos="0.173205 -0.1 0"/>
      <!-- hoist gripper: drop arms of the hoist that locate the hand unit laterally through elastomer
           bushings (class hoist_gripper). Three cables alone leave the hand unit a mechanism in swing and
           twist (only gravity resists it: a 5 mm pendulum would be needed); this compliance is the named
           element that carries the lateral stiffness of k3. -->
      <geom name="hoist_gripper_arm_x" type="capsule" fromto="0.35 0 0 0.35 0 -0.5" size="0.012" material="frame"/>
      <geom name="hoist_gripper_arm_y" type="capsule" fromto="0 0.35 0 0 0.35 -0.5" size="0.012" material="frame"/>
      <site name="hoist_gripper_x_frame" pos="0.35 0 -0.5"/>
      <site name="hoist_gripper_y_frame" pos="0 0.35 -0.5"/>
    </body>
  </worldbody>
</mujoco>
