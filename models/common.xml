<!-- Shared settings of every oht-twin scene: units SI (m, kg, s, N, A), z up, X = OHT travel, Y = lateral. -->
<mujoco>
  <compiler angle="radian" autolimits="true"/>
  <!-- 10 kHz, the thesis' FPGA control loop. Bearing friction (frictionloss) is modelled on the actuation
       VCA coils but disabled here: a Coulomb-stuck bearing has no small-signal linearization, and the
       thesis' transfer functions are friction-free fits. twin.load_scene(..., friction=True) enables it.
       Contact is off: no geom collides (contype/conaffinity 0); the flag skips collision detection (~12 % of
       a step). The end stops are joint limits, which stay on. -->
  <option timestep="1e-4" integrator="implicitfast">
    <flag frictionloss="disable" contact="disable"/>
  </option>
  <visual>
    <global offwidth="1280" offheight="960"/>
  </visual>
  <asset>
    <texture name="floor" type="2d" builtin="checker" rgb1="0.35 0.37 0.4" rgb2="0.3 0.32 0.35" width="256" height="256"/>
    <material name="floor" texture="floor" texrepeat="4 4"/>
    <material name="frame" rgba="0.25 0.45 0.85 1"/>
    <material name="hand_unit" rgba="0.15 0.15 0.15 1"/>
    <material name="foup" rgba="0.85 0.2 0.2 0.9"/>
    <material name="vca" rgba="0.7 0.7 0.72 1"/>
    <material name="magnet" rgba="0.9 0.75 0.2 1"/>
    <material name="cable" rgba="0.1 0.1 0.1 1"/>
    <material name="stinger" rgba="0.8 0.5 0.2 1"/>
  </asset>
  <default>
    <geom contype="0" conaffinity="0" mass="0"/>
    <site size="0.008" group="4"/>
    <!-- Control VCA (SUPT VCAR0033-0224-00A, Table 2.1): 1 kg magnet on a linear bearing, 22.4 mm stroke
         (+-11.2 mm) ending on the stator: a stiff, lightly damped limit = a real impact. A 5 N/m centring
         stiffness (bearing seal drag, 0.36 Hz with 1 kg) keeps the magnet from creeping off centre on a
         hand unit that tilts by microradians; without it the rest state has no equilibrium. -->
    <default class="moving_mass">
      <joint type="slide" range="-0.0112 0.0112" stiffness="5" damping="2.0" armature="0" solreflimit="0.0005 0.2"
             solimplimit="0.95 0.99 0.0005"/>
      <geom type="box" material="magnet" mass="1.0"/>
      <!-- 6.8 N/A, +-33 N peak -> +-4.853 A -->
      <motor gear="6.8" ctrlrange="-4.8529 4.8529" forcerange="-33 33"/>
    </default>
    <!-- Actuation VCA (SUPT VCAR0436-0250-00A): coil + stinger chuck, 0.5 kg, 25.4 mm stroke, 220 N peak.
         Force constant: Table 2.1's entry is illegible; 22 N/A assumed (220 N at 10 A). -->
    <default class="actuation_vca">
      <geom type="cylinder" material="vca" mass="0.5"/>
      <motor gear="22" ctrlrange="-10 10" forcerange="-220 220"/>
    </default>
    <!-- Modal stinger (The Modal Shop 2155G12) as a pinned rod: axially stiff, radially free.
         Its spring-damper is a passive actuator on the stinger tendon, so that the stinger force
         (the IEPE load cell) is a scalar sensor: force = -k (L - L0) - b dL/dt, positive in compression. -->
    <default class="stinger">
      <general gaintype="fixed" gainprm="0" biastype="affine" ctrllimited="false"/>
    </default>
    <default class="cable_vis">
      <tendon width="0.003" material="cable"/>
    </default>
    <default class="stinger_vis">
      <tendon width="0.004" material="stinger"/>
    </default>
  </default>
  <worldbody>
    <light pos="0 -1.5 3" dir="0 0.4 -1" directional="true"/>
    <geom name="floor" type="plane" size="2 2 0.05" material="floor"/>
  </worldbody>
</mujoco>
