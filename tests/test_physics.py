"""Physical invariants of the twin: passive energy, internal control force, end-stop impact."""
import mujoco
import numpy as np
import pytest

from conftest import SCENE_FILES


def _start(scene):
    m = mujoco.MjModel.from_xml_path(str(SCENE_FILES[scene]))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    return m, d


def _stinger_energy(m, d):
    """Potential energy of the stinger springs (passive affine actuators): 1/2 k (L - L0)^2."""
    e = 0.0
    for a in range(m.nu):
        if m.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_AFFINE and m.actuator_gainprm[a, 0] == 0:
            b0, b1 = m.actuator_biasprm[a, 0], m.actuator_biasprm[a, 1]
            k, rest = -b1, b0 / -b1
            e += 0.5 * k * (d.actuator_length[a] - rest) ** 2
    return e


@pytest.mark.parametrize("scene", SCENE_FILES)
def test_passive_energy_never_increases(scene):
    m, d = _start(scene)
    m.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    rng = np.random.default_rng(1)
    # kick every dof, then no input; small enough that the FOUP stays inside its clamp gap: MuJoCo's energy
    # leaves out a stop's spring (the impact's loss is test_clamp_stroke's rebound test)
    d.qvel[:] = 0.01 * rng.standard_normal(m.nv)
    energy = []
    clamps = [j for j in range(m.njnt) if m.jnt_limited[j] and "clamp" in m.joint(j).name]
    touched = False
    for k in range(20000):
        mujoco.mj_step(m, d)
        touched |= any(abs(d.qpos[m.jnt_qposadr[j]]) >= m.jnt_range[j, 1] for j in clamps)
        if k % 20 == 0:
            mujoco.mj_energyPos(m, d)
            mujoco.mj_energyVel(m, d)
            energy.append(d.energy.sum() + _stinger_energy(m, d))
    energy = np.array(energy)
    assert not touched, "the kick put the FOUP on its clamp end"
    scale = energy[0] - energy.min()
    assert scale > 0
    # non-increasing up to the integrator's bounded energy error: a discrete oscillator's energy wobbles by
    # ~(w dt)^2 of its amplitude, far below 1e-3 of what the dampers take out
    assert np.max(np.diff(energy)) <= 1e-3 * scale
    assert energy[-1] < energy[0]


@pytest.mark.parametrize("scene", ["foup_x", "foup_xy"])
def test_control_vca_is_an_internal_force(scene):
    m, d = _start(scene)
    # remove every external connection of the hand unit: no gravity, cables, gripper or stingers
    m.opt.gravity[:] = 0.0
    m.tendon_stiffness[:] = 0.0
    m.tendon_damping[:] = 0.0
    for a in range(m.nu):
        if m.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_AFFINE:
            m.actuator_biasprm[a, :3] = 0.0
    hu = m.body("hand_unit").id
    mujoco.mj_forward(m, d)
    com0 = d.subtree_com[hu].copy()
    t = np.arange(5000) * m.opt.timestep
    moved = 0.0
    for k in range(len(t)):
        d.actuator("control_x").ctrl[0] = 3.0 * np.sin(2 * np.pi * 5 * t[k])
        if scene == "foup_xy":
            d.actuator("control_y").ctrl[0] = 2.0 * np.cos(2 * np.pi * 7 * t[k])
        mujoco.mj_step(m, d)
        moved = max(moved, abs(d.qpos[m.jnt_qposadr[m.joint("moving_mass_x").id]]))
    mujoco.mj_forward(m, d)
    assert moved > 1e-3  # the magnet really travelled (mm; an external force would move the COM ~100 um), ...
    # ... yet the centre of mass of hand unit + moving masses + FOUP stayed: to 1 um, the discrete-time
    # integration error of a floating body that also tilts and twists under the offset VCA forces
    np.testing.assert_allclose(d.subtree_com[hu], com0, atol=1e-6)


def test_end_stop_impact_spikes_hand_unit_acceleration():
    def peak_acc(limits: bool):
        m, d = _start("foup_x")
        if not limits:
            m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_LIMIT
        peak = 0.0
        for k in range(3000):  # constant 4 A (27 N) drives the 1 kg magnet into its stop after ~30 ms
            d.actuator("control_x").ctrl[0] = 4.0
            mujoco.mj_step(m, d)
            if k > 10:
                peak = max(peak, abs(d.sensor("hand_unit_acc").data[0]))
        return peak, d.qpos[m.jnt_qposadr[m.joint("moving_mass_x").id]]

    hit, pos_hit = peak_acc(True)
    free, pos_free = peak_acc(False)
    assert pos_hit == pytest.approx(0.0112, abs=5e-4)  # held at the stop
    assert pos_free > 0.02  # without the stop it sails past
    # without a stop the hand unit only feels the 27 N reaction (~2 m/s^2): the impact is many times that
    assert hit > 5 * free
