<mujoco model="oht_twin_hand_unit_x">
  <include file="common.xml" />
  <default>
    <default class="frame_x"><joint stiffness="16869.9" damping="4.01253" /></default>
    <default class="frame_y"><joint stiffness="16869.9" damping="4.01253" /></default>
    <default class="frame_modal_mass"><geom mass="35.4733" /></default>
    <default class="cable"><tendon stiffness="400000" damping="50" springlength="0.50242" width="0.003" material="cable" /></default>
    <default class="hoist_gripper"><tendon stiffness="5970.87" damping="101.338" width="0.006" material="frame" /></default>
    <default class="actuation_vca_x"><joint stiffness="31466.2" damping="101.45" frictionloss="1.52413" /></default>
  </default>
  <include file="frame.xml" />
  <worldbody>
    <body name="hand_unit" pos="0 0 0.74">
      <include file="hand_unit_body.xml" />
      <include file="control_vca_x_body.xml" />
    </body>
  </worldbody>
  <include file="hand_unit.xml" />
  <include file="control_vca_x.xml" />
  <include file="actuation_vca_x.xml" />
<keyframe>
    <key name="home" qpos="-1.2030332e-05 -5.99071516e-09 6.44449872e-06 9.76207293e-05 0.740000013 0.999999997 -7.20347416e-05 2.60317892e-05 -3.94368797e-06 0.000102147626 6.44977184e-06" />
  </keyframe>
</mujoco>
