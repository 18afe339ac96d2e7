<mujoco model="oht_twin_foup_xy">
  <include file="common.xml" />
  <default>
    <default class="frame_x"><joint stiffness="17571.9" damping="28.4559" /></default>
    <default class="frame_y"><joint stiffness="17571.9" damping="28.4559" /></default>
    <default class="frame_modal_mass"><geom mass="21.2377" /></default>
    <default class="cable"><tendon stiffness="400000" damping="50" springlength="0.502379" width="0.003" material="cable" /></default>
    <default class="hoist_gripper"><tendon stiffness="9107.66" damping="0.343853" width="0.006" material="frame" /></default>
    <default class="actuation_vca_x"><joint stiffness="41887" damping="211.058" frictionloss="1.06605" /></default>
    <default class="actuation_vca_y"><joint stiffness="41887" damping="211.058" frictionloss="1.06605" /></default>
    <default class="clamp_x"><joint stiffness="3357.52" damping="52.4349" range="-0.000748364 0.000748364" solreflimit="-26412.2 -70.0303" solimplimit="0.99 0.99 0.001 0.5 2" /></default>
    <default class="clamp_y"><joint stiffness="3357.52" damping="52.4349" range="-0.000748364 0.000748364" solreflimit="-26412.2 -70.0303" solimplimit="0.99 0.99 0.001 0.5 2" /></default>
  </default>
  <include file="frame.xml" />
  <worldbody>
    <body name="hand_unit" pos="0 0 0.74">
      <include file="hand_unit_body.xml" />
      <include file="control_vca_x_body.xml" />
      <include file="control_vca_y_body.xml" />
      <include file="foup_body.xml" />
    </body>
  </worldbody>
  <include file="hand_unit.xml" />
  <include file="control_vca_x.xml" />
  <include file="control_vca_y.xml" />
  <include file="foup.xml" />
  <include file="actuation_vca_x.xml" />
  <include file="actuation_vca_y.xml" />
<keyframe>
    <key name="home" qpos="9.91584982e-06 -9.91767901e-06 -4.17782837e-06 4.17754059e-06 0.740000001 0.999999999 -2.43637222e-05 -2.44177098e-05 3.52914693e-10 -9.58150932e-05 9.56032458e-05 -5.70749753e-07 5.69487823e-07 -4.15969037e-06 4.16063152e-06" />
  </keyframe>
</mujoco>
