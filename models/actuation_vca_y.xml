<!-- Actuation VCA Y (disturbance): housing on the ground, coil on a linear bearing held at neutral by the
     extension springs (k1, b1 and the bearing friction: class actuation_vca_y, set by each scene),
     pushing the hand unit through a modal stinger with an IEPE load cell. The linear encoder on this
     VCA (1.25 um/count, quantized in twin/) is the hand-unit position sensor. -->
<mujoco>
  <worldbody>
    <geom name="disturbance_vca_y_housing" type="cylinder" size="0.06 0.06" pos="0 -0.60 0.74" quat="0.7071068 -0.7071068 0 0" material="vca"/>
    <body name="disturbance_vca_y" pos="0 -0.45 0.74">
      <joint name="disturbance_vca_y" class="actuation_vca_y" type="slide" axis="0 1 0" range="-0.0127 0.0127"
             solreflimit="0.002 1"/>
      <geom name="disturbance_vca_y_coil" class="actuation_vca" size="0.04 0.05" quat="0.7071068 -0.7071068 0 0"/>
      <site name="stinger_y_vca" pos="0 0.05 0"/>
    </body>
  </worldbody>
  <tendon>
    <spatial name="stinger_y" class="stinger_vis"><site site="stinger_y_vca"/><site site="stinger_y_hand_unit"/></spatial>
  </tendon>
  <actuator>
    <motor name="disturbance_y" class="actuation_vca" joint="disturbance_vca_y"/>
    <!-- stinger: k = 1e7 N/m, b = 200 N s/m, rest length 0.20 m: biasprm = (k L0, -k, -b) -->
    <general name="stinger_y" class="stinger" tendon="stinger_y" biasprm="2e6 -1e7 -200"/>
  </actuator>
  <sensor>
    <jointpos name="hand_unit_pos_y" joint="disturbance_vca_y"/>
    <actuatorfrc name="disturbance_force_y" actuator="stinger_y"/>
  </sensor>
</mujoco>
