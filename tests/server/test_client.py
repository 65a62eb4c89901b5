"""The Python client klimt.client against `klimt serve` (started here on a free loopback port) and
against the library in this process (the klimt module): identical numbers."""
import os
import pathlib
import subprocess
import tempfile
import threading
import time

import grpc
import numpy as np
import pytest

import klimt
from klimt.client import Client, ClientError, RemoteWorld

SOURCE = pathlib.Path(__file__).resolve().parents[2]
CLI = os.environ.get("KLIMT_CLI", str(SOURCE / "build" / "klimt"))
UR5 = "robots/ur5_dh.yaml"          # relative to the first --data folder (assets)
ARM = "robots/industrial6.yaml"     # with masses: for the worlds


@pytest.fixture(scope="module")
def server():
    """A server on 127.0.0.1:PORT, ready once its --port-file is written; SIGTERM at the end must exit 0."""
    with tempfile.TemporaryDirectory() as tmp:
        port_file = pathlib.Path(tmp) / "port"
        proc = subprocess.Popen([CLI, "serve", "--listen", "127.0.0.1:0", "--port-file", str(port_file),
                                 "--work-dir", str(pathlib.Path(tmp) / "work"), "--grace-ms", "300",
                                 "--data", str(SOURCE / "assets"), "--data", str(SOURCE / "tests" / "server" / "data")],
                                stdout=subprocess.DEVNULL)
        deadline = time.monotonic() + 60
        while not port_file.exists() or not port_file.read_text().strip():
            assert proc.poll() is None, "klimt serve exited at start"
            assert time.monotonic() < deadline, "klimt serve did not write its port within 60 s"
            time.sleep(0.02)
        yield f"127.0.0.1:{port_file.read_text().strip()}"
        proc.terminate()
        assert proc.wait(timeout=60) == 0


@pytest.fixture
def client(server):
    with Client(server) as c:
        yield c


def local(path):
    return klimt.load_model(str(SOURCE / "assets" / path))


def test_model_fk_jacobian_are_the_librarys(client):
    m = local(UR5)
    r = client.load_model(UR5)
    assert (r.nq, r.nv, r.name) == (m.nq, m.nv, m.name)
    assert r.link_names == m.link_names
    assert np.array_equal(r.q_initial, m.q_initial)
    rng = np.random.default_rng(3)
    d = klimt.Data(m)
    for _ in range(10):
        q = rng.uniform(-1.5, 1.5, m.nq)
        klimt.fk(m, d, q)
        assert np.array_equal(client.fk(r, q, "tool0"), d.frame_pose("tool0"))
        assert np.array_equal(client.fk(r, q)[: len(m.link_names)], d.body_poses())
        assert np.array_equal(client.jacobian(r, q, "tool0"), klimt.jacobian(m, d, q, "tool0"))
        assert np.array_equal(client.jacobian(r, q, "tool0", "local"), klimt.jacobian(m, d, q, "tool0", "local"))


def test_ik_and_plan_are_the_librarys(client):
    m = local(UR5)
    r = client.load_model(UR5)
    targets = klimt.fk_many(m, "tool0", np.random.default_rng(5).uniform(-1.2, 1.2, (6, m.nq)))
    for X in targets:
        a = client.ik(r, "tool0", X, time_budget=2.0)
        b = klimt.ik(m, "tool0", X, time_budget=2.0)
        assert a.success and np.array_equal(a.q, b.q) and a.iterations == b.iterations
    batch = client.ik_many(r, "tool0", targets, time_budget=2.0)
    assert np.array_equal(batch.q, klimt.ik_many(m, "tool0", targets, time_budget=2.0).q)
    program = [{"ptp": {"to": [0.3, -1.0, 1.0, 0, 0.2, 0], "speed": 0.5}}, {"wait": 0.1}]
    p = client.plan(r, program, sample_rate=50)
    t = klimt.plan(m, program)
    assert p.duration == t.duration
    assert p.q.shape == (len(p.t), m.nq)


def test_world_steps_are_the_librarys(client):
    m = local(ARM)
    r = client.load_model(ARM)
    w = client.create_world(r)
    here = klimt.World(m)
    here.set_state(m.q_initial, np.zeros(m.nv))
    tau = np.linspace(0.01, 0.06, m.nv)
    s = client.step(w, 200, tau)
    here.step(200, tau)
    assert s.steps == 200
    assert np.array_equal(s.q, here.q) and np.array_equal(s.v, here.v)
    assert np.array_equal(client.get_state(w).q_all, here.q_all)
    s = client.step(w, 100, targets=m.q_initial)
    assert s.steps == 300
    assert client.contacts(w) == []
    client.close_world(w)
    with pytest.raises(ClientError) as e:
        client.get_state(w)
    assert e.value.code == grpc.StatusCode.NOT_FOUND and w.id in e.value.details


def test_watch_sees_every_kth_step(client, server):
    r = client.load_model(ARM)
    w = client.create_world(r, shared=True)
    seen = []
    started = threading.Event()

    def observe():
        with Client(server) as observer:
            for s in observer.watch(w, every=25, initial=True):
                seen.append(s)
                started.set()
                if s.steps >= 100:
                    break

    t = threading.Thread(target=observe)
    t.start()
    assert started.wait(30)
    for _ in range(4):
        client.step(w, 25, np.zeros(r.nv))
    t.join(30)
    assert [s.sequence for s in seen] == [0, 1, 2, 3, 4]
    assert [s.steps for s in seen] == [0, 25, 50, 75, 100]
    client.close_world(w)


def test_render_png_and_rgb(client):
    r = client.load_model(UR5)
    rgb = client.render(r, r.q_initial, width=160, height=120)
    assert rgb.shape == (120, 160, 3) and rgb.dtype == np.uint8 and rgb.std() > 1
    w = client.create_world(client.load_model(ARM))
    png = client.render(w, png=True, width=160, height=120)
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert isinstance(w, RemoteWorld)


def test_scene_world_and_run(client):
    scene = str(SOURCE / "tests" / "server" / "data" / "short.yaml")
    w = client.create_world(scene=scene)
    s = client.step(w, 100, program=True)
    assert s.steps == 100 and "box" in s.objects
    progress = []
    report = client.run_scene(scene, video=False, plots=False, progress=lambda t, total: progress.append(t))
    assert pathlib.Path(report["output_dir"], "trajectory.csv").exists()
    assert "trajectory.csv" in report["files"]
    # The run's files over the wire: the bytes on the server's disk.
    data = client.run_file(report["run_id"], "trajectory.csv")
    assert data == pathlib.Path(report["output_dir"], "trajectory.csv").read_bytes()
    with pytest.raises(ClientError) as e:
        client.run_file(report["run_id"], "../../x")
    assert e.value.code == grpc.StatusCode.INVALID_ARGUMENT


def test_refusals_name_the_field_and_the_server_goes_on(client):
    r = client.load_model(UR5)
    with pytest.raises(ClientError) as e:
        client.fk(r, np.zeros(5))
    assert e.value.code == grpc.StatusCode.INVALID_ARGUMENT and "q has 5 entries" in e.value.details
    with pytest.raises(ClientError) as e:
        client.load_model("/etc/passwd")
    assert e.value.code == grpc.StatusCode.PERMISSION_DENIED
    with pytest.raises(ClientError) as e:
        client.fk("m-0-nothing", np.zeros(6))
    assert e.value.code == grpc.StatusCode.NOT_FOUND and "m-0-nothing" in e.value.details
    assert client.fk(r, r.q_initial, "tool0").shape == (4, 4)
