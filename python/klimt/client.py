"""klimt.client: a client of ``klimt serve`` (the gRPC service of proto/klimt/v1/klimt.proto).

The server process holds the models and worlds; this client sends numpy arrays and gets numpy
arrays back, with methods named as in the library (load_model, fk, ik, create_world, step,
get_state, render, run_scene, watch)::

    from klimt.client import Client
    with Client("127.0.0.1:50051") as c:                 # token="..." when the server wants one
        ur5 = c.load_model("robots/ur5_dh.yaml")          # a path inside the server's --data
        X = c.fk(ur5, ur5.q_initial, "tool0")             # (4, 4) ndarray
        world = c.create_world(ur5)
        state = c.step(world, 100, tau=np.zeros(ur5.nv))  # state.q, state.v, state.t ...

The client opens a session when it is made; the server releases the session's worlds and models
after its grace period once the client is gone (close(), the end of a ``with`` block, or the
process dying). A refused call raises ClientError with the gRPC status code and the server's
message (which names the field or the id).

Needs Debian's python3-grpcio and python3-protobuf; the messages and stubs (klimt.v1) are
generated from the proto when klimt is built.
"""
import json as _json
import os as _os
from dataclasses import dataclass, field
from typing import Callable, Iterator, List, Optional

import grpc
import numpy as np

from . import _program_text  # the library's own: text, path or list of dicts -> (YAML, source)
from .v1 import klimt_pb2 as pb
from .v1 import klimt_pb2_grpc as pb_grpc

__all__ = ["Client", "ClientError", "RemoteModel", "RemoteWorld", "State", "IkResult", "IkBatch", "Plan"]


class ClientError(RuntimeError):
    """A call the server refused: ``code`` is the grpc.StatusCode, ``details`` the server's message."""

    def __init__(self, code, details):
        super().__init__(f"{code.name}: {details}")
        self.code = code
        self.details = details


@dataclass
class RemoteModel:
    """A model the server holds (ModelDescription)."""
    id: str
    name: str
    source: str
    nq: int
    nv: int
    nq_all: int
    joint_names: List[str]
    link_names: List[str]
    frame_names: List[str]
    lower: np.ndarray
    upper: np.ndarray
    q_initial: np.ndarray


@dataclass
class RemoteWorld:
    """A world the server holds (WorldDescription)."""
    id: str
    model: RemoteModel
    dt: float
    object_names: List[str]
    from_scene: bool
    role: str
    program_duration: float = 0.0


@dataclass
class State:
    """A world's state after its last step."""
    steps: int
    t: float
    q: np.ndarray
    v: np.ndarray
    q_all: np.ndarray
    tau: np.ndarray
    objects: dict = field(default_factory=dict)  # name -> (4, 4) pose
    energy: float = 0.0
    sequence: int = 0  # watch(): 0, 1, 2, ... (a gap: states were dropped)


@dataclass
class IkResult:
    q: np.ndarray
    success: bool
    status: str
    pos_error: float
    rot_error: float
    iterations: int
    restarts: int
    reason: str

    def __bool__(self):
        return self.success


@dataclass
class IkBatch:
    q: np.ndarray          # (N, nq)
    success: np.ndarray    # (N,) bool
    pos_error: np.ndarray  # (N,)
    rot_error: np.ndarray  # (N,)
    iterations: np.ndarray  # (N,)
    status: List[str]
    reason: List[str]

    def __len__(self):
        return len(self.status)


@dataclass
class Plan:
    duration: float
    t: np.ndarray  # (samples,)
    q: np.ndarray  # (samples, nq)
    v: np.ndarray  # (samples, nv)
    a: np.ndarray  # (samples, nv)


def _array(values):
    return np.array(values, dtype=np.float64)


def _flat(x, what):
    a = np.asarray(x, dtype=np.float64)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{what}: not every entry is a finite number")
    return a.ravel().tolist()


def _pose(x, what):
    a = np.asarray(x, dtype=np.float64)
    if a.shape != (4, 4):
        raise ValueError(f"{what}: expected a (4, 4) pose, got shape {a.shape}")
    return a.ravel().tolist()


def _model(d):
    return RemoteModel(d.model_id, d.name, d.source, d.nq, d.nv, d.nq_all, list(d.joint_names), list(d.link_names),
                       list(d.frame_names), _array(d.lower), _array(d.upper), _array(d.q_initial))


def _world(d):
    return RemoteWorld(d.world_id, _model(d.model), d.dt, list(d.object_names), d.from_scene, d.role, d.program_duration)


def _state(s):
    objects = {o.name: _array(o.pose).reshape(4, 4) for o in s.objects}
    return State(s.steps, s.t, _array(s.q), _array(s.v), _array(s.q_all), _array(s.tau), objects, s.energy, s.sequence)


def _ik(r):
    return IkResult(_array(r.q), r.success, r.status, r.pos_error, r.rot_error, r.iterations, r.restarts, r.reason)


class Client:
    """A connection to ``klimt serve`` at "HOST:PORT" or "unix:PATH"."""

    def __init__(self, address="127.0.0.1:50051", token=None, *, timeout=600.0, max_message_mb=64,
                 connect_timeout=10.0, session=True):
        self.address = address
        self.timeout = timeout
        self._channel = grpc.insecure_channel(address, options=[
            ("grpc.max_send_message_length", max_message_mb << 20),
            ("grpc.max_receive_message_length", max_message_mb << 20),
            # a receive window for a whole picture (see client.cpp)
            ("grpc.http2.lookahead_bytes", 8 << 20)])
        try:
            grpc.channel_ready_future(self._channel).result(timeout=connect_timeout)
        except grpc.FutureTimeoutError:
            self._channel.close()
            raise ClientError(grpc.StatusCode.UNAVAILABLE, f"cannot connect to '{address}' within {connect_timeout} s")
        self._stub = pb_grpc.KlimtStub(self._channel)
        self._metadata = [("authorization", f"Bearer {token}")] if token else []
        self.session_id = ""
        self._session = None
        if session:
            # The session's stream stays open (unread) while this client lives; its first message
            # names the session.
            self._session = self._stub.Connect(pb.ConnectRequest(), metadata=self._metadata)
            try:
                event = next(self._session)
            except grpc.RpcError as e:
                self._channel.close()
                raise ClientError(e.code(), e.details()) from None
            self.session_id = event.session_id
            self._metadata = self._metadata + [("klimt-session", self.session_id)]

    # ---- plumbing ----

    def _call(self, method, request, stream=False):
        # stream: the call object to iterate (errors surface while reading it, see _stream).
        try:
            return method(request, metadata=self._metadata, timeout=self.timeout)
        except grpc.RpcError as e:
            raise ClientError(e.code(), e.details()) from None

    def _stream(self, call) -> Iterator:
        try:
            yield from call
        except grpc.RpcError as e:
            raise ClientError(e.code(), e.details()) from None

    def close(self):
        """Ends the session (the server releases its worlds after its grace period) and the channel."""
        if self._session is not None:
            self._session.cancel()
            self._session = None
        self._channel.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def server_status(self):
        """Counters of the server: dict with worlds, models, sessions, max_worlds, ..."""
        r = self._call(self._stub.ServerStatus, pb.ServerStatusRequest())
        return {k: getattr(r, k) for k in ("worlds", "models", "sessions", "max_worlds", "max_models",
                                           "max_message_bytes", "compute_threads", "version")}

    # ---- models ----

    def load_model(self, path=None, *, content=None, format=None, source_name=None) -> RemoteModel:
        """Loads a robot file: `path` inside the server's --data folders, or its text as `content`
        (format 'urdf' or 'yaml')."""
        if (path is None) == (content is None):
            raise ValueError("load_model: give path or content")
        if path is not None:
            req = pb.LoadModelRequest(path=_os.fspath(path))
        else:
            req = pb.LoadModelRequest(content=content.encode() if isinstance(content, str) else content,
                                      format=format or "", source_name=source_name or "")
        return _model(self._call(self._stub.LoadModel, req))

    def model_info(self, model) -> RemoteModel:
        return _model(self._call(self._stub.ModelInfo, pb.ModelRef(model_id=_id(model))))

    def close_model(self, model):
        self._call(self._stub.CloseModel, pb.ModelRef(model_id=_id(model)))

    def fk(self, model, q, frames=None):
        """World poses at q: (4, 4) for one frame name, (N, 4, 4) for a list of them, and for
        None every link, then every end effector."""
        one = isinstance(frames, str)
        names = [frames] if one else list(frames or [])
        r = self._call(self._stub.Fk, pb.FkRequest(model_id=_id(model), q=_flat(q, "fk: q"), frames=names))
        poses = np.array([p.matrix for p in r.poses], dtype=np.float64).reshape(-1, 4, 4)
        return poses[0] if one else poses

    def jacobian(self, model, q, frame, expressed="world"):
        """Geometric Jacobian (6, nv) of `frame` at q, in 'world' or 'local' axes."""
        if expressed not in ("world", "local"):
            raise ValueError(f"jacobian: expressed is '{expressed}', expected 'world' or 'local'")
        r = self._call(self._stub.Jacobian, pb.JacobianRequest(model_id=_id(model), q=_flat(q, "jacobian: q"),
                                                               frame=frame, local=expressed == "local"))
        return _array(r.values).reshape(r.rows, r.cols)

    @staticmethod
    def _ik_options(tolerance_position, tolerance_orientation, max_iterations, time_budget, max_restarts,
                    random_seed, null_space, null_space_gain):
        return pb.IkOptions(tolerance_position=tolerance_position, tolerance_orientation=tolerance_orientation,
                            max_iterations=max_iterations, time_budget=time_budget,
                            max_restarts=-1 if max_restarts == 0 else max_restarts, random_seed=random_seed,
                            null_space=null_space, null_space_gain=null_space_gain)

    def ik(self, model, frame, target, seed=None, *, position_only=False, tolerance_position=1e-6,
           tolerance_orientation=1e-5, max_iterations=200, time_budget=0.005, max_restarts=1000, random_seed=1,
           null_space="none", null_space_gain=0.1) -> IkResult:
        """Inverse kinematics of `frame` to `target` (4, 4), as klimt.ik."""
        req = pb.IkRequest(model_id=_id(model), frame=frame, target=_pose(target, "ik: target"),
                           seed=[] if seed is None else _flat(seed, "ik: seed"), position_only=position_only,
                           options=self._ik_options(tolerance_position, tolerance_orientation, max_iterations,
                                                    time_budget, max_restarts, random_seed, null_space,
                                                    null_space_gain))
        return _ik(self._call(self._stub.Ik, req))

    def ik_many(self, model, frame, targets, seeds=None, *, warm_start=False, position_only=False,
                tolerance_position=1e-6, tolerance_orientation=1e-5, max_iterations=200, time_budget=0.005,
                max_restarts=1000, random_seed=1, null_space="none", null_space_gain=0.1) -> IkBatch:
        """Each of targets (N, 4, 4), from seeds (N, nq) or q_initial (warm_start: the previous solution)."""
        t = np.asarray(targets, dtype=np.float64)
        if t.ndim != 3 or t.shape[1:] != (4, 4):
            raise ValueError(f"ik_many: targets must have shape (N, 4, 4), got {t.shape}")
        req = pb.IkBatchRequest(model_id=_id(model), frame=frame, targets=_flat(t, "ik_many: targets"),
                                seeds=[] if seeds is None else _flat(seeds, "ik_many: seeds"), warm_start=warm_start,
                                position_only=position_only,
                                options=self._ik_options(tolerance_position, tolerance_orientation, max_iterations,
                                                         time_budget, max_restarts, random_seed, null_space,
                                                         null_space_gain))
        rs = self._call(self._stub.IkBatch, req).results
        return IkBatch(np.array([r.q for r in rs], dtype=np.float64).reshape(len(rs), -1),
                       np.array([r.success for r in rs], dtype=bool), _array([r.pos_error for r in rs]),
                       _array([r.rot_error for r in rs]), np.array([r.iterations for r in rs], dtype=np.int64),
                       [r.status for r in rs], [r.reason for r in rs])

    def plan(self, model, program, q_start=None, *, frame="", rate=1000.0, profile="trapezoidal",
             sample_rate=100.0) -> Plan:
        """Plans a program (YAML text, a file path or a list of dicts, as klimt.plan) and samples the
        trajectory at `sample_rate` Hz (the end is always a sample)."""
        req = pb.PlanRequest(model_id=_id(model), program=_program_text(program)[0],
                             q_start=[] if q_start is None else _flat(q_start, "plan: q_start"), frame=frame,
                             rate=rate, profile=profile, sample_rate=sample_rate)
        r = self._call(self._stub.Plan, req)
        n = r.samples
        return Plan(r.duration, _array(r.t), _array(r.q).reshape(n, -1), _array(r.v).reshape(n, -1),
                    _array(r.a).reshape(n, -1))

    # ---- worlds ----

    def create_world(self, model=None, *, scene=None, dt=0.0, integrator="", ground=True, gravity=None,
                     controller="", omega=0.0, zeta=0.0, objects=None, shared=False,
                     lockstep_controllers=0) -> RemoteWorld:
        """A world from a loaded model, or from a scene file (`scene`, inside the server's --data).
        objects: dicts {name, shape: 'box'|'sphere'|'cylinder', size, radius, length, mass, pose}."""
        if (model is None) == (scene is None):
            raise ValueError("create_world: give a model or scene=PATH")
        req = pb.CreateWorldRequest(
            options=pb.WorldOptions(dt=dt, integrator=integrator, no_ground=not ground,
                                    gravity=[] if gravity is None else _flat(gravity, "create_world: gravity")),
            controller=pb.ControllerOptions(kind=controller, omega=omega, zeta=zeta), shared=shared,
            lockstep_controllers=lockstep_controllers)
        if model is not None:
            req.model_id = _id(model)
        else:
            req.scene_path = _os.fspath(scene)
        for o in objects or []:
            spec = req.objects.add(name=o.get("name", ""), shape=o.get("shape", "box"), radius=o.get("radius", 0),
                                   length=o.get("length", 0), mass=o.get("mass", 0))
            if "size" in o:
                spec.size.extend(_flat(o["size"], "create_world: objects size"))
            if "pose" in o:
                spec.pose.extend(_pose(o["pose"], "create_world: objects pose"))
        return _world(self._call(self._stub.CreateWorld, req))

    def join_world(self, world, as_controller=False) -> RemoteWorld:
        """Joins a shared world as an observer, or as a controller of a lockstep world."""
        return _world(self._call(self._stub.JoinWorld, pb.JoinWorldRequest(world_id=_id(world),
                                                                           as_controller=as_controller)))

    def set_state(self, world, q, v=None) -> State:
        req = pb.SetStateRequest(world_id=_id(world), q=_flat(q, "set_state: q"),
                                 v=[] if v is None else _flat(v, "set_state: v"))
        return _state(self._call(self._stub.SetState, req))

    def step(self, world, n=1, tau=None, *, targets=None, target_velocities=None, program=False,
             joints=None) -> State:
        """n steps with torques `tau` (nv), or towards `targets` (nq) with the built-in controller,
        or along a scene world's planned `program`; none of them: the last torques go on.
        joints (lockstep worlds): the coordinates this client's input sets."""
        req = pb.StepRequest(world_id=_id(world), n=int(n), joints=[int(j) for j in (joints or [])])
        given = sum(x is not None and x is not False for x in (tau, targets, program or None))
        if given > 1:
            raise ValueError("step: give one of tau, targets, program")
        if tau is not None:
            req.torques.values.extend(_flat(tau, "step: tau"))
        elif targets is not None:
            req.targets.q.extend(_flat(targets, "step: targets"))
            if target_velocities is not None:
                req.targets.v.extend(_flat(target_velocities, "step: target_velocities"))
        elif program:
            req.program = True
        return _state(self._call(self._stub.Step, req))

    def get_state(self, world) -> State:
        return _state(self._call(self._stub.GetState, pb.WorldRef(world_id=_id(world))))

    def contacts(self, world):
        """Contacts of the last step: list of dicts (body_a, body_b, point, normal, normal_force)."""
        r = self._call(self._stub.Contacts, pb.WorldRef(world_id=_id(world)))
        return [{"body_a": c.body_a, "body_b": c.body_b, "point": _array(c.point), "normal": _array(c.normal),
                 "normal_force": c.normal_force} for c in r.contacts]

    def close_world(self, world):
        self._call(self._stub.CloseWorld, pb.WorldRef(world_id=_id(world)))

    def watch(self, world, every=1, *, initial=False) -> Iterator[State]:
        """The world's state every `every`-th step as it steps (a generator; close it or break out
        of the loop to stop watching). initial: the present state first."""
        call = self._stub.WatchWorld(pb.WatchRequest(world_id=_id(world), every=every, initial=initial),
                                     metadata=self._metadata)
        try:
            for s in self._stream(call):
                yield _state(s)
        finally:
            call.cancel()  # the loop was left early (GeneratorExit) or the stream ended

    # ---- pictures and scene runs ----

    def render(self, subject, q=None, *, width=640, height=480, png=False, camera=None):
        """A picture of a RemoteModel at q (None: q_initial) or of a RemoteWorld as it stands:
        (height, width, 3) uint8, or the PNG file's bytes with png=True. camera: dict with
        position, target (3 each), optionally up and fov_deg; None: framed automatically."""
        req = pb.RenderRequest(width=width, height=height,
                               encoding=pb.RenderRequest.PNG if png else pb.RenderRequest.RGB)
        if isinstance(subject, RemoteWorld):
            req.world_id = subject.id
        else:
            req.model_id = _id(subject)
            if q is not None:
                req.q.extend(_flat(q, "render: q"))
        if camera is not None:
            req.camera.position.extend(_flat(camera["position"], "render: camera position"))
            req.camera.target.extend(_flat(camera["target"], "render: camera target"))
            if "up" in camera:
                req.camera.up.extend(_flat(camera["up"], "render: camera up"))
            req.camera.fov_deg = camera.get("fov_deg", 0)
        chunks, w, h = [], 0, 0
        for c in self._stream(self._call(self._stub.Render, req, stream=True)):
            chunks.append(c.data)
            w, h = c.width, c.height
        data = b"".join(chunks)
        if png:
            return data
        return np.frombuffer(data, dtype=np.uint8).reshape(h, w, 3)

    def run_scene(self, path, *, progress: Optional[Callable[[float, float], None]] = None, video=None, plots=None,
                  keyframes=None, replay=None, width=None, height=None):
        """Runs a scene file (inside the server's --data) as ``klimt run`` does; returns its report.json
        parsed, plus "output_dir" (on the server's machine) and "files". progress(sim_time, total_time)
        is called as it runs."""
        req = pb.RunSceneRequest(scene_path=_os.fspath(path))
        for name, value in (("video", video), ("plots", plots), ("keyframes", keyframes), ("replay", replay),
                            ("width", width), ("height", height)):
            if value is not None:
                setattr(req, name, value)
        report = None
        for e in self._stream(self._call(self._stub.RunScene, req, stream=True)):
            if e.HasField("progress") and progress is not None:
                progress(e.progress.sim_time, e.progress.total_time)
            if e.HasField("report"):
                report = e.report
        if report is None:
            raise ClientError(grpc.StatusCode.INTERNAL, "run_scene: the run ended without a report")
        result = _json.loads(report.report_json)
        result.setdefault("output_dir", report.output_dir)
        result.setdefault("files", list(report.files))
        result.setdefault("run_id", report.run_id)
        return result

    def run_file(self, run_id, name):
        """The bytes of a file a scene run wrote: run_id from run_scene's result ("run_id"), name
        one of its "files" (e.g. "trajectory.csv")."""
        req = pb.RunFileRequest(run_id=run_id, name=name)
        return b"".join(c.data for c in self._stream(self._call(self._stub.GetRunFile, req, stream=True)))


def _id(x):
    if isinstance(x, (RemoteModel, RemoteWorld)):
        return x.id
    if isinstance(x, str):
        return x
    raise TypeError(f"expected a RemoteModel, RemoteWorld or an id, not {type(x).__name__}")
