<mujoco model="oht_twin_foup_xy">
  <include file="common.xml" />
  <default>
    <default class="frame_x"><joint stiffness="12119.9" damping="67.3288" /></default>
    <default class="frame_y"><joint stiffness="12119.9" damping="67.3288" /></default>
    <default class="frame_modal_mass"><geom mass="11.0075" /></default>
    <default class="cable"><tendon stiffness="98644.7" damping="0.1" springlength="0.502027" width="0.003" material="cable" /></default>
    <default class="actuation_vca_x"><joint stiffness="54956.5" damping="294.733" /></default>
    <default class="actuation_vca_y"><joint stiffness="54956.5" damping="294.733" /></default>
    <default class="clamp_x"><joint stiffness="5537.44" damping="0.01" /></default>
    <default class="clamp_y"><joint stiffness="5537.44" damping="0.01" /></default>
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
    <key name="home" qpos="2.70594398e-05 -2.70549037e-05 -6.00986251e-06 5.99269903e-06 0.740000006 0.999999992 -9.20822429e-05 -9.21571938e-05 -1.86680875e-08 -0.000361624832 0.000361330711 -1.3061082e-06 1.30504591e-06 -5.96742456e-06 5.96678277e-06" />
  </keyframe>
</mujoco>
