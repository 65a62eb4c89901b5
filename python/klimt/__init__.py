"""klimt: robot chains, kinematics, dynamics, planning, simulation (Bullet) and offscreen rendering (OSMesa).

A thin layer over klimt's C++ library (the compiled extension ``klimt._klimt``): numpy arrays in,
numpy arrays out; long calls (IK, batches, planning, stepping, rendering, scene runs) release the GIL.

    import klimt
    model = klimt.load_model("ur5.urdf")
    data = klimt.Data(model)
    klimt.fk(model, data, model.q_initial)
    X = data.frame_pose("tool0")                  # 4x4 ndarray
    result = klimt.ik(model, "tool0", X)          # IkResult(q, success, pos_error, ...)

Errors in klimt's input raise ``klimt.Error`` (a RuntimeError) with klimt's message; arrays of the
wrong shape or dtype raise ``ValueError`` naming the argument and both shapes.
"""
import json as _json
import os as _os

from ._klimt import (  # noqa: F401
    Chain,
    Data,
    DivergenceError,
    Error,
    IkBatch,
    IkResult,
    Model,
    Renderer,
    Simulation,
    Trajectory,
    World,
    aba,
    crba,
    fk,
    fk_many,
    forward_dynamics,
    ik,
    ik_many,
    jacobian,
    jacobian_many,
    load_chain,
    load_model,
    mount,
    nonlinear_effects,
    render,
    rnea,
)
from . import _klimt

DivergenceError.__doc__ = ("A simulation that went numerically wrong (NaN, a body far beyond any physical speed); "
                           "the message names the step, the time and the body.")

__all__ = [
    "Chain", "Data", "DivergenceError", "Error", "IkBatch", "IkResult", "Model", "Renderer", "Simulation",
    "Trajectory", "World", "aba", "crba", "fk", "fk_many", "forward_dynamics", "ik", "ik_many", "jacobian",
    "jacobian_many", "load_chain", "load_model", "mount", "nonlinear_effects", "plan", "render", "rnea", "run_scene",
]


def _program_text(program):
    """(text, source) of a program given as YAML text, a file path or a list of dicts."""
    if isinstance(program, _os.PathLike):
        program = _os.fspath(program)
    if isinstance(program, str):
        if "\n" not in program and _os.path.isfile(program):
            with open(program, encoding="utf-8") as f:
                return f.read(), program
        if "\n" not in program and program.strip().endswith((".yaml", ".yml")) and ":" not in program:
            raise Error(f"{program}: cannot be read (no such program file)")
        return program, "<program>"
    if isinstance(program, (list, tuple)):
        # JSON is YAML (flow style): one motion per line, so that messages point at the entry.
        lines = ",\n".join(_json.dumps(motion) for motion in program)
        return "[\n" + lines + "\n]\n", "<program>"
    raise TypeError(f"plan: program must be YAML text, a file path or a list of dicts, not {type(program).__name__}")


def plan(model, program, q_start=None, *, frame="", rate=1000.0, profile="trapezoidal"):
    """Plans a program of motions into a Trajectory.

    program: YAML text, the path of a program file, or a list of dicts in the same form, e.g.
    ``[{"ptp": {"to": [0, -1.3, 1.4, -1.7, -1.57, 0], "speed": 0.5}}, {"wait": 0.3}]``.
    q_start (nq,) defaults to model.q_initial; frame is the TCP of Cartesian motions (default: the
    first RTCP); rate (Hz) the IK rate of Cartesian motions; profile 'trapezoidal', 'double-s' or
    'quintic'. Raises klimt.Error naming the motion, time and joint when it cannot be planned.
    Releases the GIL.
    """
    text, source = _program_text(program)
    return _klimt._plan(model, text, source, q_start, frame, float(rate), profile)


def run_scene(path, out_dir=None, *, video=None, plots=None, gif=None, frames=None, width=None, height=None,
              fps=None, package_paths=None):
    """Runs a scene file as ``klimt run`` does (assemble, plan, simulate, render, report) and returns
    its report.json parsed with json, plus "output_dir" and "files" (written, relative to it).

    out_dir defaults to out/SCENE_NAME; the keyword options override the scene's ``output:``
    (None: the scene's). Raises klimt.Error (nothing is left in the output folder then).
    Releases the GIL for the whole run.
    """
    report, output_dir, files = _klimt._run_scene(_os.fspath(path), "" if out_dir is None else _os.fspath(out_dir),
                                                  video, plots, gif, frames, width, height, fps, package_paths)
    result = _json.loads(report)
    result.setdefault("output_dir", output_dir)
    result.setdefault("files", list(files))
    return result
