<!-- Actuation VCA X (disturbance): housing on the ground, coil on a linear bearing held at neutral by the
     extension springs (k1, b1 and the bearing friction: class actuation_vca_x, set by each scene),
     pushing the hand unit through a modal stinger with an IEPE load cell. The linear encoder on this
     VCA (1.25 um/count, quantized in twin/) is the hand-unit position sensor. -->
<mujoco>
  <worldbody>
    <geom name="disturbance_vca_x_housing" type="cylinder" size="0.06 0.06" pos="-0.65 0 0.74" quat="0.7071068 0 0.7071068 0" material="vca"/>
    <body name="disturbance_vca_x" pos="-0.50 0 0.74">
      <joint name="disturbance_vca_x" class="actuation_vca_x" type="slide" axis="1 0 0" range="-0.0127 0.0127"
             solreflimit="0.002 1"/>
      <geom name="disturbance_vca_x_coil" class="actuation_vca" size="0.04 0.05" quat="0.7071068 0 0.7071068 0"/>
      <site name="stinger_x_vca" pos="0.05 0 0"/>
    </body>
  </worldbody>
  <tendon>
    <spatial name="stinger_x" class="stinger_vis"><site site="stinger_x_vca"/><site site="stinger_x_hand_unit"/></spatial>
  </tendon>
  <actuator>
    <motor name="disturbance_x" class="actuation_vca" joint="disturbance_vca_x"/>
    <!-- stinger: k = 1e7 N/m, b = 200 N s/m, rest length 0.20 m: biasprm = (k L0, -k, -b) -->
    <general name="stinger_x" class="stinger" tendon="stinger_x" biasprm="2e6 -1e7 -200"/>
  </actuator>
  <sensor>
    <jointpos name="hand_unit_pos_x" joint="disturbance_vca_x"/>
    <actuatorfrc name="disturbance_force_x" actuator="stinger_x"/>
  </sensor>
</mujoco>
