<!-- Hoist cables (three elastic spatial tendons, frame anchor to hand-unit gripper) and the hand-unit
     accelerometer. Cable axial stiffness/damping and rest length: class "cable", set by each scene. -->
<mujoco>
  <tendon>
    <spatial name="cable_1" class="cable"><site site="cable_1_top"/><site site="cable_1_bottom"/></spatial>
    <spatial name="cable_2" class="cable"><site site="cable_2_top"/><site site="cable_2_bottom"/></spatial>
    <spatial name="cable_3" class="cable"><site site="cable_3_top"/><site site="cable_3_bottom"/></spatial>
  </tendon>
  <sensor>
    <!-- PCB 3713F1110G triaxial, DC response: reads +g on z at rest -->
    <accelerometer name="hand_unit_acc" site="hand_unit_accelerometer"/>
  </sensor>
</mujoco>
