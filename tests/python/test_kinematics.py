"""Models, chains, forward kinematics, Jacobians and inverse kinematics, against the C++ command line."""
import gc

import numpy as np
import pytest

from conftest import IIWA, PANDA, ROBOTIQ, SEVEN_DOF, UR5, UR5_DH, cli, q_text, random_q


@pytest.mark.parametrize("path", [UR5, PANDA, IIWA, SEVEN_DOF, UR5_DH])
def test_fk_equals_the_command_line(klimt, path):
    model = klimt.load_model(str(path))
    data = klimt.Data(model)
    rng = np.random.default_rng(7)
    for _ in range(3):
        q = random_q(model, rng)
        klimt.fk(model, data, q)
        frames = cli("fk", path, f"--q={q_text(q)}", "--json")
        assert {f["frame"] for f in frames} == set(model.link_names) | set(model.frame_names)
        for f in frames:
            X = np.array(f["matrix"]).reshape(4, 4)
            np.testing.assert_allclose(data.frame_pose(f["frame"]), X, atol=1e-12, err_msg=f["frame"])


def test_model_properties(klimt):
    model = klimt.load_model(str(PANDA))
    assert model.name == "panda"
    assert model.nq == len(model.joint_names) == 8  # finger2 mimics finger1
    assert model.nq_all == 9 and len(model.all_joint_names) == 9
    assert model.lower.shape == model.upper.shape == model.q_initial.shape == (8,)
    assert np.all(model.lower < model.upper)
    assert "panda_link8" in model.link_names
    seven = klimt.load_model(str(SEVEN_DOF))
    assert seven.frame_names == ["tool0"] and seven.joint_names[0] == "lift"
    assert seven.classification["open"]


def test_q_all_is_a_read_only_view_that_keeps_its_data(klimt):
    model = klimt.load_model(str(PANDA))
    data = klimt.Data(model)
    klimt.fk(model, data, np.full(8, 0.02))
    view = data.q_all
    assert view.shape == (9,) and not view.flags.writeable and not view.flags.owndata
    with pytest.raises(ValueError):
        view[0] = 1
    np.testing.assert_allclose(view, 0.02)  # the mimic finger too
    klimt.fk(model, data, np.full(8, 0.03))
    np.testing.assert_allclose(view, 0.03)  # no copy: it follows the Data
    del data, model
    gc.collect()
    np.testing.assert_allclose(view, 0.03)  # the view holds the Data (and the Data its Model)


def test_data_keeps_its_model_alive(klimt):
    data = klimt.Data(klimt.load_model(str(UR5)))
    gc.collect()
    klimt.fk(data.model, data, np.zeros(6))
    assert data.frame_pose("tool0").shape == (4, 4)


def test_jacobian_against_finite_differences(klimt):
    model = klimt.load_model(str(PANDA))
    data = klimt.Data(model)
    q = random_q(model, np.random.default_rng(3))
    J = klimt.jacobian(model, data, q, "panda_hand_tcp")
    assert J.shape == (6, model.nv)
    h = 1e-6
    for i in range(model.nv):
        dq = np.zeros(model.nq)
        dq[i] = h
        klimt.fk(model, data, q + dq)
        p1 = data.frame_pose("panda_hand_tcp")
        klimt.fk(model, data, q - dq)
        p0 = data.frame_pose("panda_hand_tcp")
        np.testing.assert_allclose(J[:3, i], (p1[:3, 3] - p0[:3, 3]) / (2 * h), atol=1e-6)
        dR = (p1[:3, :3] - p0[:3, :3]) / (2 * h) @ p0[:3, :3].T  # skew(w)
        np.testing.assert_allclose(J[3:, i], [dR[2, 1], dR[0, 2], dR[1, 0]], atol=1e-5)
    local = klimt.jacobian(model, data, q, "panda_hand_tcp", "local")
    klimt.fk(model, data, q)
    R = data.frame_pose("panda_hand_tcp")[:3, :3]
    np.testing.assert_allclose(local[3:], R.T @ J[3:], atol=1e-12)


def test_batch_forms_equal_single_calls(klimt):
    model = klimt.load_model(str(UR5))
    data = klimt.Data(model)
    rng = np.random.default_rng(11)
    Q = np.array([random_q(model, rng) for _ in range(20)])
    X = klimt.fk_many(model, "tool0", Q)
    Js = klimt.jacobian_many(model, "tool0", Q)
    assert X.shape == (20, 4, 4) and Js.shape == (20, 6, 6)
    for i in range(20):
        klimt.fk(model, data, Q[i])
        np.testing.assert_array_equal(X[i], data.frame_pose("tool0"))
        np.testing.assert_array_equal(Js[i], klimt.jacobian(model, data, Q[i], "tool0"))


@pytest.mark.parametrize("path,frame", [(UR5, "tool0"), (PANDA, "panda_hand_tcp"), (SEVEN_DOF, "tool0")])
def test_ik_solves_targets_made_by_fk(klimt, path, frame):
    model = klimt.load_model(str(path))
    data = klimt.Data(model)
    rng = np.random.default_rng(5)
    for _ in range(5):
        q = random_q(model, rng)
        klimt.fk(model, data, q)
        target = data.frame_pose(frame)
        r = klimt.ik(model, frame, target, time_budget=0.05)
        assert r.success and r.status == "solved" and r.reason == "", r
        assert r.pos_error < 1e-6 and r.rot_error < 1e-5
        klimt.fk(model, data, r.q)
        np.testing.assert_allclose(data.frame_pose(frame), target, atol=1e-5)
        assert np.all(r.q >= model.lower - 1e-12) and np.all(r.q <= model.upper + 1e-12)


def test_ik_many(klimt):
    model = klimt.load_model(str(UR5))
    rng = np.random.default_rng(9)
    Q = np.array([random_q(model, rng) for _ in range(8)])
    targets = klimt.fk_many(model, "tool0", Q)
    batch = klimt.ik_many(model, "tool0", targets, time_budget=0.05)
    assert len(batch) == 8 and batch.q.shape == (8, 6) and batch.success.dtype == bool
    assert batch.success.all(), batch.reason
    np.testing.assert_allclose(klimt.fk_many(model, "tool0", batch.q), targets, atol=1e-5)
    seeded = klimt.ik_many(model, "tool0", targets, Q)  # seeded at the answers: no iterations needed
    np.testing.assert_allclose(seeded.q, Q, atol=1e-9)


def test_ik_unreachable_does_not_raise(klimt):
    model = klimt.load_model(str(UR5))
    target = np.eye(4)
    target[:3, 3] = [5, 0, 0]
    r = klimt.ik(model, "tool0", target, time_budget=0.002)
    assert not r.success and not r and r.status in ("out-of-time", "iteration-limit") and r.reason
    assert "ik(model, frame, target" in klimt.ik.__doc__


def test_chain_mount_separate_classify(klimt):
    arm = klimt.load_chain(str(UR5_DH))
    gripper = klimt.load_chain(str(ROBOTIQ))
    assert "tool0" in arm.end_effector_names
    assembly = arm.mount("tool0", gripper)
    assert assembly.mounts == [gripper.name]
    assert set(gripper.link_names) <= {n.split("/")[-1] for n in assembly.link_names}
    model = assembly.compile()
    assert model.nq == klimt.load_model(str(UR5_DH)).nq + 1  # the gripper's one independent joint
    host, guest = assembly.separate(gripper.name)
    assert sorted(host.link_names) == sorted(arm.link_names)
    assert sorted(guest.link_names) == sorted(gripper.link_names)
    assert klimt.mount(arm, "tool0", gripper).link_names == assembly.link_names
    c = arm.classify()
    assert c["connected"] and c["open"] and not c["closed"]
    assert "links:" in arm.to_yaml()


def test_bad_inputs_raise_clear_errors(klimt, tmp_path):
    with pytest.raises(klimt.Error, match="no_such.urdf"):
        klimt.load_model(str(tmp_path / "no_such.urdf"))
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nlinks:\n  - name: a\n    successors: [{name: nowhere}]\n")
    with pytest.raises(klimt.Error, match="bad.yaml"):
        klimt.load_model(str(bad))
    assert issubclass(klimt.Error, RuntimeError)
    model = klimt.load_model(str(UR5))
    data = klimt.Data(model)
    with pytest.raises(ValueError, match=r"fk: q has shape \(5,\), expected \(6,\)"):
        klimt.fk(model, data, np.zeros(5))
    with pytest.raises(ValueError, match=r"q has shape \(2, 3\)"):
        klimt.fk(model, data, np.zeros((2, 3)))
    with pytest.raises(ValueError, match="q has dtype complex128"):
        klimt.fk(model, data, np.zeros(6, dtype=complex))
    with pytest.raises(ValueError, match=r"target has shape \(3, 3\), expected \(4, 4\)"):
        klimt.ik(model, "tool0", np.eye(3))
    with pytest.raises(ValueError, match=r"seed has shape \(7,\)"):
        klimt.ik(model, "tool0", np.eye(4), np.zeros(7))
    with pytest.raises(ValueError, match=r"fk_many: Q has shape \(4, 5\), expected \(N, 6\)"):
        klimt.fk_many(model, "tool0", np.zeros((4, 5)))
    with pytest.raises(klimt.Error, match="no link or end effector named 'tool1'.*tool0"):
        klimt.jacobian(model, data, np.zeros(6), "tool1")
    other = klimt.Data(klimt.load_model(str(UR5)))
    with pytest.raises(ValueError, match="the Data was made for model"):
        klimt.fk(model, other, np.zeros(6))
    klimt.fk(model, data, [0, 0, 0, 0, 0, 0])  # lists and ints are numbers too
