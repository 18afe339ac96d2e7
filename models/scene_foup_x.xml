<mujoco model="oht_twin_foup_x">
  <include file="common.xml" />
  <default>
    <default class="frame_x"><joint stiffness="354.593" damping="3.30399" /></default>
    <default class="frame_y"><joint stiffness="354.593" damping="3.30399" /></default>
    <default class="frame_modal_mass"><geom mass="1.03305" /></default>
    <default class="cable"><tendon stiffness="119431" damping="1222.07" springlength="0.502136" width="0.003" material="cable" /></default>
    <default class="actuation_vca_x"><joint stiffness="23264.7" damping="123.824" /></default>
    <default class="clamp_x"><joint stiffness="4655.07" damping="0.01" /></default>
    <default class="clamp_y"><joint stiffness="4655.07" damping="0.01" /></default>
  </default>
  <include file="frame.xml" />
  <worldbody>
    <body name="hand_unit" pos="0 0 0.74">
      <include file="hand_unit_body.xml" />
      <include file="control_vca_x_body.xml" />
      <include file="foup_body.xml" />
    </body>
  </worldbody>
  <include file="hand_unit.xml" />
  <include file="control_vca_x.xml" />
  <include file="foup.xml" />
  <include file="actuation_vca_x.xml" />
<keyframe>
    <key name="home" qpos="-0.00053831828 -6.37212306e-06 -5.8627936e-06 0.00233910876 0.740006532 0.999999528 -0.000937352315 0.000250862669 -5.60519316e-05 0.000984178478 4.22841881e-06 1.58031004e-05 8.20487297e-06" />
  </keyframe>
</mujoco>
