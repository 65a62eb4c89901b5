"""Fixtures of the Python tests: the klimt module (PYTHONPATH=build/python), the CLI to compare with
(KLIMT_CLI, default build/klimt) and the shared real robots (KLIMT_SHARED_ROBOTS)."""
import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

SOURCE_DIR = pathlib.Path(__file__).resolve().parents[2]
CLI = os.environ.get("KLIMT_CLI", str(SOURCE_DIR / "build" / "klimt"))
ROBOTS = pathlib.Path(os.environ.get("KLIMT_SHARED_ROBOTS", str(SOURCE_DIR.parent / "shared" / "robots")))
ASSETS = SOURCE_DIR / "assets" / "robots"

UR5 = ROBOTS / "ur5" / "ur_description" / "urdf" / "ur5.urdf"
PANDA = ROBOTS / "franka_panda" / "example-robot-data" / "robots" / "panda_description" / "urdf" / "panda.urdf"
ROBOTIQ = ROBOTS / "robotiq_2f85" / "robotiq_2f_85_gripper_visualization" / "urdf" / "robotiq_arg2f_85_model.urdf"
IIWA = ROBOTS / "kuka_iiwa_bullet" / "kuka_iiwa" / "model.urdf"
SEVEN_DOF = ASSETS / "seven_dof.yaml"
UR5_DH = ASSETS / "ur5_dh.yaml"


def cli(*args, json_output=True):
    """Runs the klimt command line; its parsed JSON output (or stdout)."""
    result = subprocess.run([CLI, *map(str, args)], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, f"klimt {' '.join(map(str, args))}: {result.stderr}"
    return json.loads(result.stdout) if json_output else result.stdout


def q_text(q):
    return ",".join(repr(float(x)) for x in q)


def random_q(model, rng):
    lo = np.where(np.isfinite(model.lower), model.lower, -np.pi)
    hi = np.where(np.isfinite(model.upper), model.upper, np.pi)
    return lo + (hi - lo) * rng.random(model.nq)


@pytest.fixture(scope="session")
def klimt():
    import klimt as k
    return k


@pytest.fixture(scope="session", autouse=True)
def robots_present():
    assert (ROBOTS / "README.md").exists(), f"no shared robots at {ROBOTS} (set KLIMT_SHARED_ROBOTS)"
    assert os.access(CLI, os.X_OK), f"no klimt command line at {CLI} (set KLIMT_CLI)"
