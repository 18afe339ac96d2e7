<mujoco model="oht_twin_foup_x">
  <include file="common.xml" />
  <default>
    <default class="frame_x"><joint stiffness="159775" damping="140.121" /></default>
    <default class="frame_y"><joint stiffness="159775" damping="140.121" /></default>
    <default class="frame_modal_mass"><geom mass="140.916" /></default>
    <default class="cable"><tendon stiffness="400000" damping="50" springlength="0.502387" width="0.003" material="cable" /></default>
    <default class="hoist_gripper"><tendon stiffness="20057.7" damping="40.9889" width="0.006" material="frame" /></default>
    <default class="actuation_vca_x"><joint stiffness="3173.16" damping="60.0504" frictionloss="0.493952" /></default>
    <default class="clamp_x"><joint stiffness="1885.19" damping="19.3402" range="-0.000929553 0.000929553" solreflimit="-26412.2 -70.0303" solimplimit="0.99 0.99 0.001 0.5 2" /></default>
    <default class="clamp_y"><joint stiffness="1885.19" damping="19.3402" range="-0.000929553 0.000929553" solreflimit="-26412.2 -70.0303" solimplimit="0.99 0.99 0.001 0.5 2" /></default>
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
    <key name="home" qpos="-2.26022938e-07 -3.00074071e-11 1.13819452e-05 2.64631936e-05 0.740000002 0.999999999 -4.72966846e-05 2.32321524e-05 -1.77579581e-07 9.11629331e-05 9.6714772e-07 1.96894805e-06 1.13807038e-05" />
  </keyframe>
</mujoco>
