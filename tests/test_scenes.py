"""Scenes load with plain MuJoCo, follow the naming contract and step without warnings."""
import mujoco
import numpy as np
import pytest

from conftest import SCENE_FILES

CONTRACT = {
    "hand_unit_x": (["disturbance_x", "control_x"], ["hand_unit_pos_x", "moving_mass_pos_x", "hand_unit_acc",
                                                     "disturbance_force_x"]),
    "foup_x": (["disturbance_x", "control_x"], ["hand_unit_pos_x", "moving_mass_pos_x", "hand_unit_acc", "foup_acc",
                                                "disturbance_force_x"]),
    "foup_xy": (["disturbance_x", "disturbance_y", "control_x", "control_y"],
                ["hand_unit_pos_x", "hand_unit_pos_y", "moving_mass_pos_x", "moving_mass_pos_y", "hand_unit_acc",
                 "foup_acc", "disturbance_force_x", "disturbance_force_y"]),
}


@pytest.mark.parametrize("scene", SCENE_FILES)
def test_contract_names(scene):
    m = mujoco.MjModel.from_xml_path(str(SCENE_FILES[scene]))
    actuators, sensors = CONTRACT[scene]
    for a in actuators:
        assert m.actuator(a).id >= 0
    for s in sensors:
        assert m.sensor(s).id >= 0
    assert m.sensor("hand_unit_acc").dim[0] == 3
    assert m.key("home").id >= 0
    if scene != "foup_xy":  # single-axis scenes omit the _y items
        for name in ("disturbance_y", "control_y"):
            assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, name) == -1
    # control VCA: 6.8 N/A, +-33 N, +-11.2 mm
    c = m.actuator("control_x")
    assert c.gear[0] == pytest.approx(6.8)
    assert c.ctrlrange[1] * 6.8 == pytest.approx(33.0, rel=1e-4)
    assert m.joint("moving_mass_x").range[1] == pytest.approx(0.0112)
    assert m.body("moving_mass_x").mass[0] == pytest.approx(1.0)


@pytest.mark.parametrize("scene", SCENE_FILES)
def test_every_element_named(scene):
    m = mujoco.MjModel.from_xml_path(str(SCENE_FILES[scene]))
    for obj, count in ((mujoco.mjtObj.mjOBJ_BODY, m.nbody), (mujoco.mjtObj.mjOBJ_JOINT, m.njnt),
                       (mujoco.mjtObj.mjOBJ_GEOM, m.ngeom), (mujoco.mjtObj.mjOBJ_SITE, m.nsite),
                       (mujoco.mjtObj.mjOBJ_TENDON, m.ntendon), (mujoco.mjtObj.mjOBJ_ACTUATOR, m.nu),
                       (mujoco.mjtObj.mjOBJ_SENSOR, m.nsensor)):
        for i in range(1 if obj == mujoco.mjtObj.mjOBJ_BODY else 0, count):
            assert mujoco.mj_id2name(m, obj, i), f"unnamed {obj.name} #{i}"


@pytest.mark.parametrize("scene", SCENE_FILES)
def test_home_is_rest_and_steps_without_warning(scene):
    m = mujoco.MjModel.from_xml_path(str(SCENE_FILES[scene]))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    for _ in range(5000):
        mujoco.mj_step(m, d)
    assert all(w.number == 0 for w in d.warning)
    # the keyframe is the settled rest state: 0.5 s later nothing has moved by more than 1 um
    assert np.max(np.abs(d.qpos - m.key("home").qpos)) < 1e-6
    # the DC accelerometer reads gravity alone at rest (tilted by the microradians the hand unit leans)
    acc = d.sensor("hand_unit_acc").data
    assert np.linalg.norm(acc) == pytest.approx(9.81, abs=1e-3) and np.max(np.abs(acc[:2])) < 1e-2


@pytest.mark.parametrize("scene", SCENE_FILES)
def test_driven_steps_without_warning(scene):
    m = mujoco.MjModel.from_xml_path(str(SCENE_FILES[scene]))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    t = np.arange(10000) * m.opt.timestep
    for k in range(len(t)):
        d.actuator("disturbance_x").ctrl[0] = 2.0 * np.sin(2 * np.pi * 4 * t[k])
        d.actuator("control_x").ctrl[0] = 1.0 * np.sin(2 * np.pi * 9 * t[k])
        mujoco.mj_step(m, d)
    assert all(w.number == 0 for w in d.warning)
    assert np.all(np.isfinite(d.qpos))
