"""The plant interface: the twin and a linear model behave as the physics and python-control say."""
import control
import mujoco
import numpy as np
import pytest

from conftest import SCENE_FILES
from controllers.lumped_model import lumped_ss
from controllers.thesis_models import THESIS_TFS
from sysid.linear_plant import LinearPlant
from sysid.plant import InputError, Plant, run_open_loop
from twin import native_step
from twin import plant as twin_plant
from twin.errors import DivergenceError
from twin.names import readings
from twin.parameters import lumped_parameters
from twin.plant import TwinPlant
from twin.scenes import home_qpos, load_model


def _sine(n, f_hz, dt, amp):
    return amp * np.sin(2 * np.pi * f_hz * dt * np.arange(n))


def test_twin_plant_is_a_plant_and_matches_a_plain_mj_step_loop():
    plant = TwinPlant("foup_x", inputs=["disturbance_x"], outputs=["hand_unit_pos_x", "hand_unit_acc_x"])
    assert isinstance(plant, Plant)
    u = _sine(2000, 4.0, plant.dt, 0.3)
    y = run_open_loop(plant, u, ["disturbance_x"], ["hand_unit_pos_x", "hand_unit_acc_x"])
    model = mujoco.MjModel.from_xml_path(str(SCENE_FILES["foup_x"]))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    act = model.actuator("disturbance_x").id
    pos = model.sensor_adr[model.sensor("hand_unit_pos_x").id]
    acc = model.sensor_adr[model.sensor("hand_unit_acc").id]
    ref = np.empty((len(u), 2))
    for k, c in enumerate(u):
        data.ctrl[act] = c
        mujoco.mj_step(model, data)
        ref[k] = data.sensordata[pos], data.sensordata[acc]
    np.testing.assert_array_equal(y, ref)


def test_batch_copies_equal_a_single_copy_and_qpos_mode_equals_sensor_mode():
    u = _sine(1500, 6.0, 1e-4, 0.5)[None, :, None]
    single = TwinPlant("hand_unit_x", inputs=["disturbance_x"], outputs=["hand_unit_pos_x"])
    assert single._record == "qpos"  # positions only: read from qpos with the sensor stage off
    y1 = single.advance(u)
    single.reset(3)
    y3 = single.advance(np.repeat(u, 3, axis=0))
    sensors = TwinPlant("hand_unit_x", inputs=["disturbance_x"], outputs=["hand_unit_pos_x", "hand_unit_acc_z"])
    ys = sensors.advance(u)[:, :, :1]
    for y in (y3[0], y3[1], y3[2], ys[0]):
        np.testing.assert_array_equal(y, y1[0])
    # a subset of copies advances alone
    y_sub = single.advance(u, copies=[1])
    assert y_sub.shape == (1, 1500, 1)


@pytest.mark.parametrize("outputs", [["hand_unit_pos_x"], ["hand_unit_pos_x", "foup_acc_x"]])
def test_one_copy_stepped_from_python_reads_what_the_compiled_step_reads(monkeypatch, outputs):
    """Where MuJoCo's library is not found the one-copy plant steps ``mujoco.mj_step`` from Python: the same
    readings, bit for bit, in qpos mode and in sensor mode, over calls that carry the state between them (a short
    stretch, stepped from Python either way, between two long ones)."""
    if twin_plant.MJ_STEP is None:
        pytest.skip("MuJoCo's C library not found: the plant only steps from Python here")
    long, short = 2 * twin_plant._COMPILED_FROM, twin_plant._COMPILED_FROM // 2
    n = 2 * long + short
    u = np.column_stack([_sine(n, 7.0, 1e-4, 2.0), _sine(n, 3.0, 1e-4, 1.0)])[None]
    plant = TwinPlant("foup_xy", inputs=["disturbance_x", "disturbance_y"], outputs=outputs, friction=True)
    ys = []
    for stepping in ("compiled", "python"):
        if stepping == "python":
            monkeypatch.setattr(twin_plant, "MJ_STEP", None)
        plant.reset(1)
        ys.append(np.concatenate([plant.advance(u[:, :long]), plant.advance(u[:, long:long + short]),
                                  plant.advance(u[:, long + short:])], axis=1))
        if stepping == "compiled":
            assert native_step.play.signatures  # the long stretches did go through the compiled loop
    np.testing.assert_array_equal(ys[0], ys[1])
    assert np.abs(ys[0]).max() > 0


def test_measured_plant_quantizes_the_encoder_and_delays_one_sample():
    plant = TwinPlant("hand_unit_x", inputs=["disturbance_x"], outputs=["hand_unit_pos_x"], measured=True)
    ideal = TwinPlant("hand_unit_x", inputs=["disturbance_x"], outputs=["hand_unit_pos_x"])
    u = _sine(800, 8.0, 1e-4, 2.0)[None, :, None]
    y, y_ideal = plant.advance(u)[0, :, 0], ideal.advance(u)[0, :, 0]
    counts = y / 1.25e-6
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)
    np.testing.assert_allclose(y[1:], y_ideal[:-1], atol=0.63e-6)  # half a count, one sample late


def test_divergence_is_reported_with_time_and_signal(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo logs its warning to MUJOCO_LOG.TXT in the working folder
    model = load_model("hand_unit_x")
    model.opt.timestep = 0.02  # far beyond the stinger's stability limit
    plant = TwinPlant(model, inputs=["disturbance_x"], outputs=["hand_unit_pos_x", "hand_unit_acc_x"])
    with pytest.raises(DivergenceError, match=r"diverged at t = [0-9.]+ s"):
        plant.advance(np.full((1, 3000, 1), 5.0))
    plant.reset(2)  # the batch path reports it too, naming the copy
    with pytest.raises(DivergenceError, match=r"diverged at t = [0-9.]+ s \(copy [01]\)"):
        plant.advance(np.full((2, 3000, 1), 5.0))


def test_unknown_input_or_output_is_refused():
    with pytest.raises(InputError, match="no output"):
        TwinPlant("hand_unit_x", outputs=["hand_unit_pos_y"])
    with pytest.raises(InputError, match="no input"):
        TwinPlant("hand_unit_x", inputs=["disturbance_y"])


def test_linear_plant_dc_gain_and_mimo_response_match_python_control():
    # DC gain of eq 3.8 after a long step: 27.76 * 661.9 / (626.4 * 4411)
    tf = THESIS_TFS["3.8"].tf
    plant = LinearPlant(tf, 1e-3, ["u"], ["y"])
    y = run_open_loop(plant, np.ones(20000), ["u"], ["y"])[:, 0]
    assert y[-1] == pytest.approx(27.76 * 661.9 / (626.4 * 4411), rel=1e-6)
    # the lumped MIMO model, both inputs at once, equals python-control's own simulation
    model = load_model("foup_xy")
    sys = lumped_ss(lumped_parameters(model, "x", home_qpos(model)))
    dt = 1e-3
    plant = LinearPlant(sys, dt, ["F_dist", "F_ctrl"], [f"y{i}" for i in range(sys.noutputs)])
    n = 3000
    u = np.column_stack([_sine(n, 3.0, dt, 1.0), _sine(n, 7.0, dt, 0.5)])
    y = run_open_loop(plant, u, plant.inputs, plant.outputs)
    ref = control.forced_response(control.sample_system(sys, dt, "zoh"), np.arange(n) * dt, u.T).outputs.T
    np.testing.assert_allclose(y, ref, atol=1e-9 * np.abs(ref).max())
    # state carries over between calls: two halves equal one run
    plant.reset(1)
    y2 = np.concatenate([plant.advance(u[None, :1000])[0], plant.advance(u[None, 1000:])[0]])
    np.testing.assert_allclose(y2, y, atol=1e-12 * np.abs(y).max())


def test_an_open_loop_rollout_reads_as_the_plant_and_refuses_a_step_mujoco_warns_on():
    """:func:`twin.plant.open_loop_rollout` (the replay's one run) gives the readings a ``TwinPlant`` copy gives,
    to the bit; a NaN current sample makes MuJoCo warn and reset its data, which raises instead of reading on."""
    model = load_model("foup_xy", friction=True)
    cur = 0.3 * np.sin(2 * np.pi * 6.0 * np.arange(3000) * 1e-4)[:, None] * np.array([[1.0, -0.5]])
    outputs = ["hand_unit_acc_x", "hand_unit_acc_y", "hand_unit_pos_x", "foup_acc_y"]
    plant = TwinPlant(model, inputs=["disturbance_x", "disturbance_y"], outputs=outputs)
    want = run_open_loop(plant, cur, plant.inputs, outputs)
    rows = [readings(model)[o][1] for o in outputs]
    assert np.array_equal(twin_plant.open_loop_rollout(model, cur, "xy")["sensordata"][:, rows], want)
    cur[1000, 1] = np.nan
    with pytest.raises(DivergenceError, match="MuJoCo warning"):
        twin_plant.open_loop_rollout(model, cur, "xy")
