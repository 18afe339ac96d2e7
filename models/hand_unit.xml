<!-- Hoist cables (three elastic spatial tendons, frame anchor to hand-unit gripper), the hoist-gripper
     bushings (horizontal tendons, class hoist_gripper) and the hand-unit accelerometer. Cable rest length
     (so that the cables carry the hanging weight) and the gripper values are set by each scene. -->
<mujoco>
  <tendon>
    <spatial name="cable_1" class="cable"><site site="cable_1_top"/><site site="cable_1_bottom"/></spatial>
    <spatial name="cable_2" class="cable"><site site="cable_2_top"/><site site="cable_2_bottom"/></spatial>
    <spatial name="cable_3" class="cable"><site site="cable_3_top"/><site site="cable_3_bottom"/></spatial>
    <spatial name="hoist_gripper_x" class="hoist_gripper"><site site="hoist_gripper_x_frame"/><site site="hoist_gripper_x_hand_unit"/></spatial>
    <spatial name="hoist_gripper_y" class="hoist_gripper"><site site="hoist_gripper_y_frame"/><site site="hoist_gripper_y_hand_unit"/></spatial>
  </tendon>
  <sensor>
    <!-- PCB 3713F1110G triaxial, DC response: reads +g on z at rest -->
    <accelerometer name="hand_unit_acc" site="hand_unit_accelerometer"/>
  </sensor>
</mujoco>
