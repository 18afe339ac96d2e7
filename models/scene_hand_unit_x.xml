<mujoco model="oht_twin_hand_unit_x">
  <include file="common.xml" />
  <default>
    <default class="frame_x"><joint stiffness="15029.9" damping="0.110966" /></default>
    <default class="frame_y"><joint stiffness="15029.9" damping="0.110966" /></default>
    <default class="frame_modal_mass"><geom mass="33.6227" /></default>
    <default class="cable"><tendon stiffness="379368" damping="822482" springlength="0.502416" width="0.003" material="cable" /></default>
    <default class="actuation_vca_x"><joint stiffness="37563.8" damping="230.927" /></default>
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
    <key name="home" qpos="-2.261163e-05 -4.02540312e-07 -2.26267432e-05 0.00345649113 0.740013285 0.99999921 -0.00123956587 2.28647153e-05 -0.000206805452 8.87151586e-05 9.04728964e-06" />
  </keyframe>
</mujoco>
