"""The dm_control Physics view of the twin (twin.physics): named accessors on the naming contract."""
import mujoco
import numpy as np
import pytest
from dm_control import mujoco as dm_mujoco

from conftest import SCENE_FILES
from twin import names
from twin.errors import InputError, SceneError
from twin.physics import Physics
from twin.scenes import home_qpos, load_model

# MuJoCo's accelerometer reading of a hand unit at rest: gravity's share along the sensor's axes (the hand
# unit hangs tilted by a few 1e-5 rad) plus the rest left by the keyframe's 9-digit qpos. Measured at home:
# at most 9.1e-4 m/s^2 (hand_unit_x, X), against 0.01 m/s^2 of accelerometer noise and the scenarios' 0.35-0.63 m/s^2 open-loop FOUP peaks.
REST_ACC_MPS2 = 1.5e-3
# hand-unit drift over 50 ms at rest, measured <= 7e-9 m: far below one encoder count (1.25 um)
REST_DRIFT_M = 1e-7


@pytest.fixture(scope="module", params=list(SCENE_FILES))
def scene(request):
    return request.param


def test_dm_control_loads_every_scene_file(scene):
    path = str(SCENE_FILES[scene])
    plain = dm_mujoco.Physics.from_xml_path(path)
    sensors = {plain.model.id2name(i, "sensor") for i in range(plain.model.nsensor)}
    axes = "xy" if scene == "foup_xy" else "x"
    expected = {names.HAND_UNIT_ACC} | {f(a) for a in axes for f in (names.hand_unit_pos, names.moving_mass_pos,
                                                                      names.disturbance_force)}
    assert expected <= sensors
    assert (names.FOUP_ACC in sensors) == (scene != "hand_unit_x")
    assert plain.named.data.ctrl[[names.control(a) for a in axes]].shape == (len(axes),)

    twin = Physics.from_xml_path(path)
    assert isinstance(twin, Physics) and twin.axes == axes and twin.has_foup == (scene != "hand_unit_x")
    for built in (Physics.from_scene(scene), Physics.from_scene(SCENE_FILES[scene])):
        assert built.axes == axes
        np.testing.assert_array_equal(built.data.qpos, home_qpos(built.model.ptr))


def test_from_model_shares_the_model():
    model = load_model("foup_x")
    physics = Physics.from_model(model)
    assert physics.model.ptr is model
    physics.model.opt.timestep = 2e-4
    assert model.opt.timestep == 2e-4


def test_accessors_agree_with_sensordata_rows(scene):
    physics = Physics.from_scene(scene)
    n = len(physics.axes)
    physics.set_currents(control=np.full(n, 0.5), disturbance=np.linspace(1.0, -1.0, n))
    physics.step(50)
    m, sd = physics.model.ptr, physics.data.sensordata
    for i, a in enumerate(physics.axes):
        expect = {
            physics.hand_unit_position: sd[names.sensor_row(m, names.hand_unit_pos(a))],
            physics.stroke: sd[names.sensor_row(m, names.moving_mass_pos(a))],
            physics.disturbance_force: sd[names.sensor_row(m, names.disturbance_force(a))],
            physics.hand_unit_acceleration: sd[names.sensor_row(m, names.HAND_UNIT_ACC, a)],
        }
        if physics.has_foup:
            expect[physics.foup_acceleration] = sd[names.sensor_row(m, names.FOUP_ACC, a)]
        for accessor, value in expect.items():
            assert accessor(a) == value, accessor.__name__
            assert accessor()[i] == value, accessor.__name__
    assert np.abs(physics.stroke()).max() > 1e-6  # the readings moved: not a comparison of zeros
    if not physics.has_foup:
        with pytest.raises(SceneError, match="no FOUP"):
            physics.foup_acceleration()
    with pytest.raises(InputError, match="axis 'z' is not driven"):
        physics.stroke("z")


def test_steps_like_a_plain_mj_step():
    # the twin's plants step with mj_step and read sensordata after it: the view must give the same numbers
    physics = Physics.from_scene("foup_xy")
    model = load_model("foup_xy")
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(names.HOME).id)
    mujoco.mj_forward(model, data)
    np.testing.assert_array_equal(physics.data.sensordata, data.sensordata)  # stinger force included
    assert physics.disturbance_force("x") != 0.0
    physics.set_currents(control=[0.3, -0.2], disturbance=[1.0, 0.5])
    data.ctrl[[model.actuator(names.control(a)).id for a in "xy"]] = [0.3, -0.2]
    data.ctrl[[model.actuator(names.disturbance(a)).id for a in "xy"]] = [1.0, 0.5]
    physics.step(20)
    mujoco.mj_step(model, data, 20)
    np.testing.assert_array_equal(physics.data.qpos, data.qpos)
    np.testing.assert_array_equal(physics.data.sensordata, data.sensordata)
    assert physics.time() == pytest.approx(20 * physics.timestep())


def test_set_currents_writes_the_named_ctrl_entries():
    physics = Physics.from_scene("foup_xy")
    m = physics.model.ptr
    physics.set_currents(control=[1.0, -2.0], disturbance={"y": 3.0})
    ctrl = physics.data.ctrl
    assert ctrl[m.actuator(names.control("x")).id] == 1.0
    assert ctrl[m.actuator(names.control("y")).id] == -2.0
    assert ctrl[m.actuator(names.disturbance("x")).id] == 0.0
    assert ctrl[m.actuator(names.disturbance("y")).id] == 3.0
    assert ctrl[m.actuator("stinger_x").id] == 0.0  # the passive stingers are not coils
    physics.set_currents(disturbance={"x": -1.5})  # control kept, disturbance y kept
    currents = physics.currents()
    np.testing.assert_array_equal(currents.control, [1.0, -2.0])
    np.testing.assert_array_equal(currents.disturbance, [-1.5, 3.0])

    before = ctrl.copy()
    for bad, message in [(dict(control=[1.0]), "one value per driven axis"),
                         (dict(control=np.zeros((1, 2))), "got shape"),
                         (dict(control=[0.5, 0.5], disturbance=[0.0, np.nan]), "must be finite"),
                         (dict(disturbance={"x": np.inf}), "must be finite"),
                         (dict(control={"z": 1.0}), "axis 'z' is not driven")]:
        with pytest.raises(InputError, match=message) as err:
            physics.set_currents(**bad)
        assert "\n" not in str(err.value)
        np.testing.assert_array_equal(ctrl, before)  # nothing half-written

    single = Physics.from_scene("foup_x")
    with pytest.raises(InputError, match=r"one value per driven axis \(x\), got shape \(2,\)"):
        single.set_currents(control=[0.0, 0.0])


def test_limits_follow_the_model():
    physics = Physics.from_scene("foup_xy")
    limits = physics.current_limits()
    for i, a in enumerate(physics.axes):
        np.testing.assert_array_equal(limits.control[i], physics.model.ptr.actuator(names.control(a)).ctrlrange)
        np.testing.assert_array_equal(physics.stroke_limits(a), physics.model.ptr.joint(names.moving_mass(a)).range)
    lo, hi = physics.stroke_limits("x")
    assert lo < 0 < hi
    gear = physics.force_constants()
    assert np.all(gear.control > 0) and np.all(gear.disturbance > 0)
    # the peak control force is the current limit times the force constant
    np.testing.assert_allclose(limits.control[:, 1] * gear.control,
                               physics.named.model.actuator_forcerange[[names.control(a) for a in "xy"]][:, 1],
                               rtol=1e-4)


def test_reset_to_home_gives_the_keyframe(scene):
    physics = Physics.from_scene(scene)
    physics.set_currents(disturbance=np.ones(len(physics.axes)))
    physics.step(100)
    physics.reset_to_home()
    np.testing.assert_array_equal(physics.data.qpos, physics.named.model.key_qpos[names.HOME])
    assert not physics.data.qvel.any() and not physics.data.ctrl.any() and physics.time() == 0.0


def test_home_is_at_rest(scene):
    physics = Physics.from_scene(scene)
    assert np.abs(physics.hand_unit_acceleration()).max() < REST_ACC_MPS2
    if physics.has_foup:
        assert np.abs(physics.foup_acceleration()).max() < REST_ACC_MPS2
    x0 = physics.hand_unit_position()
    physics.step(500)  # 50 ms, zero currents
    assert np.abs(physics.hand_unit_acceleration()).max() < REST_ACC_MPS2
    assert np.abs(physics.hand_unit_position() - x0).max() < REST_DRIFT_M


def test_disturbance_current_pushes_along_its_force(scene):
    physics = Physics.from_scene(scene)
    hu = physics.model.ptr.body(names.HAND_UNIT).id
    for i, a in enumerate(physics.axes):
        c = names.component(a)
        # a motor pushes its joint along the joint axis by gear * current; the encoder reads that joint
        gear = physics.force_constants(a).disturbance
        axis_sign = np.sign(physics.named.model.jnt_axis[names.disturbance_vca(a)][c])
        physics.reset_to_home()
        x0, body0 = physics.hand_unit_position(), physics.data.xpos[hu].copy()
        physics.set_currents(disturbance={a: 1.0})
        physics.step(500)  # 50 ms
        moved = physics.hand_unit_position() - x0
        assert np.sign(moved[i]) == np.sign(gear) and abs(moved[i]) > 1e-4  # ~0.6-1.4 mm after 50 ms
        assert np.abs(np.delete(moved, i)).max(initial=0.0) < 1e-3 * abs(moved[i])  # the other axis barely
        assert np.sign(physics.data.xpos[hu][c] - body0[c]) == np.sign(gear) * axis_sign  # in the world too


def _trajectory(scene, seed, samples=100, hold=5):
    """Seeded random coil currents (held for ``hold`` steps each), recording every reading and qpos."""
    physics = Physics.from_scene(scene)
    rng = np.random.default_rng(seed)
    limits = physics.current_limits()
    n = len(physics.axes)
    rows = []
    for _ in range(samples):
        physics.set_currents(control=0.2 * limits.control[:, 1] * rng.uniform(-1, 1, n),
                             disturbance=0.2 * limits.disturbance[:, 1] * rng.uniform(-1, 1, n))
        physics.step(hold)
        rows.append(np.concatenate([physics.data.sensordata, physics.data.qpos]))
    return np.array(rows)


def test_same_seed_same_trajectory(scene):
    first, again, other = _trajectory(scene, 3), _trajectory(scene, 3), _trajectory(scene, 4)
    np.testing.assert_array_equal(first, again)
    assert np.abs(first - other).max() > 1e-6
