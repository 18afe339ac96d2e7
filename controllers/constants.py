"""Every number taken from the thesis or from the testbed's hardware, in SI, each with its source.

Section, equation, figure and table numbers are the thesis'. The thesis' printed transfer functions are
data of their own (:mod:`controllers.thesis_models`); everything else the project borrows from the thesis
or the hardware's data sheets lives here and only here, converted to SI once. Values the project chose
itself (tunings, study grids, seeds) live beside the code that chose them.
"""
from __future__ import annotations

# --- control voice-coil actuator (SUPT VCAR0033, section 2.1) -------------------------------------------
#: force constant of the control VCA [N/A]
CONTROL_FORCE_CONSTANT_N_PER_A = 6.8
#: peak force of the control VCA [N]
CONTROL_PEAK_FORCE_N = 33.0
#: continuous force of the control VCA [N]
CONTROL_CONTINUOUS_FORCE_N = 13.5
#: half-stroke of the control VCA's moving magnet, centre to end stop [m] (+-11.2 mm)
CONTROL_STROKE_M = 0.0112
#: the control VCA's moving magnet [kg]
CONTROL_MOVING_MASS_KG = 1.0

# --- the testbed's masses (section 5.2, eq 5.1) ------------------------------------------------------
#: hand unit + FOUP, what the control VCAs push against [kg]
HAND_UNIT_AND_FOUP_KG = 12.0

# --- measurement and loop (sections 2.1, 2.2, Table 2.2) -----------------------------------------------
#: linear encoder resolution (IT3402L, as programmed) [m/count]
ENCODER_RESOLUTION_M = 1.25e-6
#: accelerometer noise per 10 kHz sample (PCB 3713F1110G broadband resolution class), white [m/s^2 RMS]
ACCELEROMETER_NOISE_MPS2 = 0.01
#: sample period of the FPGA control loop [s] (10 kHz)
LOOP_DT_S = 1e-4
#: delay of the FPGA loop: its readings act one sample later [samples]
LOOP_DELAY_SAMPLES = 1
#: ADC resolution of the analog input module (NI 9205, Table 2.2) [bits]
ANALOG_INPUT_BITS = 16

# --- the testbed's configurations (chapter 3) -------------------------------------------------------
#: thesis equation of each scene's X-axis transfer function, force -> hand-unit displacement (eqs 3.8, 3.12,
#: 3.13; the printed functions are in :mod:`controllers.thesis_models`)
SCENE_TF = {"hand_unit_x": "3.8", "foup_x": "3.12", "foup_xy": "3.13"}

# --- system identification (section 3.2) ------------------------------------------------------------
#: hand-unit amplitude the lock-in sweeps hold (section 3.2.1) [m]
SWEEP_AMPLITUDE_M = 200e-6
#: sweep grids (fmin, fmax, df) [Hz]: testbed + hand unit, and with the FOUP (section 3.2.1)
SWEEP_GRID_HAND_UNIT_HZ = (0.2, 25.0, 0.1)
SWEEP_GRID_FOUP_HZ = (0.2, 15.0, 0.1)
#: extra phase lag of the measured FRF behind the fitted model [deg], by thesis equation (Figures 3-3 and 3-5:
#: 15 deg for eq 3.8, 8 deg for eq 3.12; eq 3.13's axis is built the same way and taken as 8 deg)
FRICTION_LAG_DEG = {"3.8": 15.0, "3.12": 8.0, "3.13": 8.0}
#: lead of the fitted model over the measurement in time, eqs 3.9-3.10 (Figure 3-4): 16.98 deg at 57.0 rad/s
TIME_LEAD_DEG, TIME_LEAD_RAD_S = 16.98, 57.0

# --- disturbance generation (section 3.3, Appendix D) ------------------------------------------------
#: critical frequency of the displacement ILC by the Nyquist test of eq D.4 (Appendix D) [rad/s]
ILC_CRITICAL_RAD_S = 216.0

# --- controllers (sections 4.2.1-4.2.2, 4.3) -----------------------------------------------------------
#: double-PI gains as printed, error in um -> current in A: K_P,HU, K_I,HU, K_P,MM, K_I,MM (section 4.2.1)
THESIS_PI_GAINS_UM = (0.006, 0.025, 0.0002, 0.0)
#: corner of the disturbance observer's low-pass Q [rad/s]: testbed + hand unit (eq 4.1), with the FOUP (eq 4.7)
OBSERVER_Q_HAND_UNIT_RAD_S = 150.0
OBSERVER_Q_FOUP_RAD_S = 80.0
#: Table 4.1: (omega [rad/s], theoretical lag [deg], measured lag [deg]) of the observed disturbance
TABLE_4_1 = ((296.5, 126.3, 126.9), (432.3, 141.7, -161.0))
#: the sines of Figure 4-3 (b)-(d), "three different vibration characteristic frequencies" (section 4.2.1) [Hz]
FIGURE_4_3_SINES_HZ = (3.0, 8.0, 20.0)
#: the DOBC keeps the hand unit within this share of the largest open-loop peak (sections 4.2.1, 4.2.2)
THRESHOLD_SHARE = 0.3

# --- results (chapter 4, section 5.2) ------------------------------------------------------------------
#: Figures 4-4 / 4-7, Table 4.2, as printed: testbed + hand unit, largest peak [um] and its reductions
TESTBED_RESULTS = {"open_loop_peak_um": 870.0, "pid_peak_um": 315.0, "dobc_peak_um": 222.5, "pid_reduction": 0.64,
                   "dobc_reduction": 0.74}
#: section 5.2, eq 5.1: momentum available [N s]; the multi-axis X FOUP peak's velocity change [m/s] and the
#: momentum it takes [N s] (0.077 m/s x 12 kg)
MOMENTUM_AVAILABLE_NS = 0.86
MOMENTUM_NEEDED_NS = 0.924
MOMENTUM_DELTA_V_MPS = 0.077

# --- the FOUP experiments in numbers (section 4.3, Figures 4-9, 4-11, 4-12; SI) ---------------------------
#: per thesis figure: scene, whether only the X actuation VCA disturbs, and per axis the open-loop and DOBC
#: peaks of the hand-unit displacement [m] and of the FOUP acceleration [m/s^2], as printed in section 4.3
FOUP_FIGURES = {
    "4-9": {"scene": "foup_x", "x_only": False,
            "axes": {"x": {"hand_unit_m": (773.75e-6, 352.5e-6), "foup_acc_mps2": (2.55, 2.15)}}},
    "4-11": {"scene": "foup_xy", "x_only": True,
             "axes": {"x": {"hand_unit_m": (445e-6, 275e-6), "foup_acc_mps2": (4.70, 4.09)}}},
    "4-12": {"scene": "foup_xy", "x_only": False,
             "axes": {"x": {"hand_unit_m": (816.25e-6, 506.25e-6), "foup_acc_mps2": (6.11, 3.53)},
                      "y": {"hand_unit_m": (736.25e-6, 538.75e-6), "foup_acc_mps2": (3.85, 2.59)}}},
}
#: eq 5.1's FOUP pulse: Figure 4-12's open-loop X peak [m/s^2] carries MOMENTUM_DELTA_V_MPS; as a half sine
#: a peak A with velocity change dv lasts pi dv / (2 A) [s] (19.8 ms)
FOUP_PULSE_PEAK_MPS2 = 6.11
FOUP_PULSE_WIDTH_S = 3.141592653589793 * MOMENTUM_DELTA_V_MPS / (2.0 * FOUP_PULSE_PEAK_MPS2)
