"""Dynamics, planning and simulation, against each other and against the C++ command line."""
import threading

import numpy as np
import pytest

from conftest import PANDA, SEVEN_DOF, SOURCE_DIR, UR5, cli, random_q

UR5_PROGRAM = SOURCE_DIR / "scenes" / "programs" / "ur5_demo.yaml"
SEVEN_PROGRAM = [
    {"ptp": {"to": [0.2, 0.3, 0.4, 0.8, 0.1, 0.3, 0.2], "speed": 0.5}},
    {"wait": 0.1},
    {"ptp": {"to": {"lift": 0.1, "elbow_pitch": 0.5}, "speed": 0.8}},
]


@pytest.mark.parametrize("path", [UR5, PANDA, SEVEN_DOF])
def test_rnea_crba_aba_are_consistent(klimt, path):
    model = klimt.load_model(str(path))
    data = klimt.Data(model)
    rng = np.random.default_rng(2)
    for _ in range(3):
        q = random_q(model, rng)
        v, a = rng.normal(size=model.nv), rng.normal(size=model.nv)
        tau = klimt.rnea(model, data, q, v, a)
        M = klimt.crba(model, data, q)
        h = klimt.nonlinear_effects(model, data, q, v)
        assert M.shape == (model.nv, model.nv)
        np.testing.assert_allclose(M, M.T, atol=1e-12)
        np.testing.assert_allclose(tau, M @ a + h, atol=1e-9 * max(1, np.abs(tau).max()))
        np.testing.assert_allclose(klimt.aba(model, data, q, v, tau), a, atol=1e-7)
        np.testing.assert_allclose(klimt.forward_dynamics(model, data, q, v, tau), a, atol=1e-7)
        np.testing.assert_allclose(klimt.rnea(model, data, q, 0 * v, 0 * a, gravity=[0, 0, 0]), 0 * a, atol=1e-12)
    with pytest.raises(ValueError, match=r"rnea: v has shape \(2,\), expected \(.*nv"):
        klimt.rnea(model, data, q, np.zeros(2), a)


def test_plan_samples_as_the_command_line(klimt):
    model = klimt.load_model(str(UR5))
    trajectory = klimt.plan(model, str(UR5_PROGRAM), frame="tool0", rate=250)  # the CLI plans at >= 250 Hz
    expected = cli("plan", UR5, UR5_PROGRAM, "--frame", "tool0", "--json")
    jt = trajectory.joint_trajectory(100)
    assert jt["joint_names"] == expected["joint_names"]
    points = expected["points"]
    assert jt["positions"].shape == (len(points), 6)
    t = np.array([p["time_from_start"]["sec"] + 1e-9 * p["time_from_start"]["nanosec"] for p in points])
    np.testing.assert_allclose(jt["t"], t, atol=1e-9)
    np.testing.assert_allclose(jt["positions"], [p["positions"] for p in points], atol=1e-12)
    np.testing.assert_allclose(jt["velocities"], [p["velocities"] for p in points], atol=1e-12)
    Q, QD, QDD = trajectory.sample_many(jt["t"])
    np.testing.assert_allclose(Q, jt["positions"], atol=1e-12)
    q, qd, qdd = trajectory.sample(jt["t"][7])
    np.testing.assert_array_equal(q, Q[7])
    np.testing.assert_array_equal(qdd, QDD[7])
    assert trajectory.duration == pytest.approx(t[-1], abs=0.01)
    assert len(trajectory.spans) == 6


def test_plan_accepts_text_files_and_lists(klimt, tmp_path):
    model = klimt.load_model(str(SEVEN_DOF))
    from_list = klimt.plan(model, SEVEN_PROGRAM)
    text = "- ptp: {to: [0.2, 0.3, 0.4, 0.8, 0.1, 0.3, 0.2], speed: 0.5}\n- wait: 0.1\n" \
           "- ptp: {to: {lift: 0.1, elbow_pitch: 0.5}, speed: 0.8}\n"
    from_text = klimt.plan(model, text)
    path = tmp_path / "p.yaml"
    path.write_text(text)
    from_file = klimt.plan(model, path)
    ts = np.linspace(0, from_text.duration, 50)
    for other in (from_list, from_file):
        assert other.duration == from_text.duration
        np.testing.assert_array_equal(other.sample_many(ts)[0], from_text.sample_many(ts)[0])
    with pytest.raises(klimt.Error, match="unknown_joint"):
        klimt.plan(model, [{"ptp": {"to": {"unknown_joint": 1}}}])
    with pytest.raises(klimt.Error, match="nope.yaml"):
        klimt.plan(model, str(tmp_path / "nope.yaml"))
    with pytest.raises(ValueError, match="q_start"):
        klimt.plan(model, text, q_start=np.zeros(3))


def recording_table(csv_text):
    lines = csv_text.strip().splitlines()
    return lines[0].split(","), np.array([[float(x) for x in line.split(",")] for line in lines[1:]])


def test_simulation_steps_as_the_command_line(klimt, tmp_path):
    program = tmp_path / "program.yaml"
    program.write_text("- ptp: {to: [0.2, 0.3, 0.4, 0.8, 0.1, 0.3, 0.2], speed: 0.5}\n- wait: 0.1\n")
    csv = tmp_path / "cli.csv"
    cli("simulate", SEVEN_DOF, "--program", program, "--csv", csv, "--json")
    model = klimt.load_model(str(SEVEN_DOF))
    world = klimt.World(model, dt=0.001, ground=False)  # the CLI's defaults
    world.set_state(model.q_initial, np.zeros(model.nv))
    trajectory = klimt.plan(model, program, rate=1000)
    sim = klimt.Simulation(world)
    sim.follow(trajectory)
    del trajectory  # the simulation keeps it
    sim.run_until(klimt.plan(model, program).duration + 0.5)
    header, expected = recording_table(csv.read_text())
    got_header, got = recording_table(sim.recording_csv())
    assert got_header == header
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9)
    rec = sim.recording()
    assert rec["joints"] == model.all_joint_names
    assert rec["q"].shape == (len(rec["t"]), 7) and rec["tau"].shape == rec["q"].shape
    np.testing.assert_allclose(rec["q"], expected[:, 1:8], atol=1e-9)
    np.testing.assert_allclose(rec["qref"][-1], [0.2, 0.3, 0.4, 0.8, 0.1, 0.3, 0.2], atol=1e-9)
    assert np.abs(rec["q"][-1] - rec["qref"][-1]).max() < 1e-3


def test_world_steps_as_the_passive_command_line(klimt, tmp_path):
    csv = tmp_path / "passive.csv"
    cli("simulate", SEVEN_DOF, "--passive", "--duration", "0.2", "--csv", csv, "--json")
    _, expected = recording_table(csv.read_text())
    model = klimt.load_model(str(SEVEN_DOF))
    world = klimt.World(model, ground=False, integrator="rk4")
    world.set_state(model.q_initial)
    for row in expected:
        world.step(int(round(row[0] / world.dt)) - world.steps)
        assert world.t == pytest.approx(row[0], abs=1e-12)
        np.testing.assert_allclose(world.q, row[1:8], atol=1e-9)
        np.testing.assert_allclose(world.v, row[8:15], atol=1e-9)


def test_world_objects_contacts_and_views(klimt):
    model = klimt.load_model(str(SEVEN_DOF))
    world = klimt.World(model, dt=0.001, ground=True)
    world.set_state(model.q_initial, np.zeros(model.nv))
    i = world.add_object("ball", "sphere", radius=0.05, mass=0.2, xyz=[1.5, 0, 0.3])
    world.add_object("crate", "box", size=[0.1, 0.1, 0.1], xyz=[1.5, 0.5, 0.05], mass=0)
    assert world.object_names == ["ball", "crate"]
    view = world.q_all
    assert not view.flags.writeable
    world.step(400, tau=klimt.rnea(model, klimt.Data(model), model.q_initial, np.zeros(7), np.zeros(7)))
    assert world.t == pytest.approx(0.4) and world.steps == 400
    np.testing.assert_array_equal(view, world.q)  # the view follows the world
    ball = world.object_pose(i)
    assert ball[2, 3] == pytest.approx(0.05, abs=2e-3)  # resting on the ground
    np.testing.assert_array_equal(world.object_pose("ball"), ball)
    contacts = world.contacts()
    assert any(c["body_a"].startswith("object") or c["body_b"].startswith("object") for c in contacts)
    assert all(c["normal_force"] > 0 for c in contacts)
    assert world.body_pose("tool0" if "tool0" in model.link_names else model.link_names[-1]).shape == (4, 4)
    with pytest.raises(ValueError, match=r"World.set_state: q has shape \(3,\), expected \(7,\)"):
        world.set_state(np.zeros(3))
    with pytest.raises(ValueError, match=r"World.step: tau has shape"):
        world.step(1, tau=np.zeros(2))
    with pytest.raises(klimt.Error, match="no object named 'bal'.*ball"):
        world.object_pose("bal")
    with pytest.raises(ValueError, match="shape is 'cone'"):
        world.add_object("c", "cone")


def test_simulation_keeps_its_world_and_model(klimt):
    model = klimt.load_model(str(SEVEN_DOF))
    sim = klimt.Simulation(klimt.World(model, ground=False), "pd", record_rate=0)
    del model
    sim.step(50)
    assert sim.world.t == pytest.approx(0.05)
    assert len(sim.recording()["t"]) >= 50


def test_two_worlds_step_in_two_threads_as_in_sequence(klimt):
    model = klimt.load_model(str(SEVEN_DOF))

    def make():
        w = klimt.World(model, ground=False, integrator="rk4")
        w.set_state(model.q_initial + 0.1)
        return w

    sequential = [make(), make()]
    for w in sequential:
        w.step(300)
    parallel = [make(), make()]
    threads = [threading.Thread(target=w.step, args=(300,)) for w in parallel]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for a, b in zip(sequential, parallel):
        np.testing.assert_array_equal(a.q, b.q)
