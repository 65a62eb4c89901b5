#!/usr/bin/python3
"""The cost of calling klimt from Python.

Per-call time of fk, jacobian and World.step from Python against the same work done by one call in
C++ (fk_many, jacobian_many, World.step(n)); the ratio is the binding's overhead. Then two threads
stepping two worlds against the same two in sequence (World.step releases the GIL).

    PYTHONPATH=build/python /usr/bin/python3 bench/python/overhead.py [MODEL] [--frame F] [--n N] [--json]
"""
import argparse
import json
import os
import pathlib
import threading
import time

import numpy as np

import klimt

ROOT = pathlib.Path(__file__).resolve().parents[2]


def best_of(fn, repeat=5):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("model", nargs="?", default=str(ROOT / "assets" / "robots" / "seven_dof.yaml"))
    p.add_argument("--frame", default=None, help="frame of fk/jacobian (default: the first end effector, else the last link)")
    p.add_argument("--n", type=int, default=20000, help="calls per measurement")
    p.add_argument("--steps", type=int, default=2000, help="world steps per measurement")
    p.add_argument("--json", action="store_true")
    a = p.parse_args()

    model = klimt.load_model(a.model)
    frame = a.frame or (model.frame_names[0] if model.frame_names else model.link_names[-1])
    data = klimt.Data(model)
    rng = np.random.default_rng(1)
    lo = np.where(np.isfinite(model.lower), model.lower, -np.pi)
    hi = np.where(np.isfinite(model.upper), model.upper, np.pi)
    Q = lo + (hi - lo) * rng.random((a.n, model.nq))
    rows = list(Q)

    def fk_loop():
        for q in rows:
            klimt.fk(model, data, q)

    def fk_pose_loop():
        for q in rows:
            klimt.fk(model, data, q)
            data.frame_pose(frame)

    def jac_loop():
        for q in rows:
            klimt.jacobian(model, data, q, frame)

    results = {"model": model.name, "frame": frame, "calls": a.n}
    t_fk = best_of(fk_loop) / a.n
    t_fk_pose = best_of(fk_pose_loop) / a.n
    t_fk_many = best_of(lambda: klimt.fk_many(model, frame, Q)) / a.n
    t_jac = best_of(jac_loop) / a.n
    t_jac_many = best_of(lambda: klimt.jacobian_many(model, frame, Q)) / a.n
    results["fk"] = {"python_us": t_fk * 1e6, "python_with_pose_us": t_fk_pose * 1e6, "batch_us": t_fk_many * 1e6,
                     "ratio": t_fk_pose / t_fk_many}
    results["jacobian"] = {"python_us": t_jac * 1e6, "batch_us": t_jac_many * 1e6, "ratio": t_jac / t_jac_many}

    def world():
        w = klimt.World(model, ground=False)
        w.set_state(model.q_initial)
        return w

    w = world()
    n = a.steps

    def py_steps():
        for _ in range(n):
            w.step()

    t_step_py = best_of(py_steps, 3) / n
    t_step_cpp = best_of(lambda: w.step(n), 3) / n
    results["world_step"] = {"python_us": t_step_py * 1e6, "cpp_loop_us": t_step_cpp * 1e6,
                             "ratio": t_step_py / t_step_cpp}

    worlds = [world(), world()]
    t_seq = best_of(lambda: [x.step(n) for x in worlds], 3)

    def threaded():
        threads = [threading.Thread(target=x.step, args=(n,)) for x in worlds]
        for t in threads:
            t.start()
        for t in threads:
            t.join()

    t_par = best_of(threaded, 3)
    results["two_worlds"] = {"sequential_s": t_seq, "threads_s": t_par, "speedup": t_seq / t_par,
                             "cpus": os.cpu_count()}

    if a.json:
        print(json.dumps(results, indent=1))
        return
    print(f"{model.name}, frame {frame}, {a.n} calls")
    print(f"  fk:         {t_fk * 1e6:7.2f} us a call from Python ({t_fk_pose * 1e6:.2f} with frame_pose), "
          f"{t_fk_many * 1e6:7.2f} us in fk_many: ratio {results['fk']['ratio']:.1f}")
    print(f"  jacobian:   {t_jac * 1e6:7.2f} us a call from Python, {t_jac_many * 1e6:7.2f} us in jacobian_many: "
          f"ratio {results['jacobian']['ratio']:.1f}")
    print(f"  World.step: {t_step_py * 1e6:7.2f} us a call from Python, {t_step_cpp * 1e6:7.2f} us in step(n): "
          f"ratio {results['world_step']['ratio']:.2f}")
    print(f"  two worlds x {n} steps: {t_seq:.3f} s in sequence, {t_par:.3f} s in two threads "
          f"(speedup {t_seq / t_par:.2f} on {os.cpu_count()} CPUs)")


if __name__ == "__main__":
    main()
