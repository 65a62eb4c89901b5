#!/usr/bin/env python3
"""klimt serve from Python (issue 16): round trips of get_state and step(1) through klimt.client
(median and 99th percentile). Starts its own server unless given --address HOST:PORT.

    PYTHONPATH=build/python /usr/bin/python3 bench/server/bench_client.py [--address A] [--cli build/klimt]
"""
import argparse
import pathlib
import subprocess
import tempfile
import time

import numpy as np

from klimt.client import Client

SOURCE = pathlib.Path(__file__).resolve().parents[2]


def measure(n, call):
    for _ in range(n // 10):
        call()
    us = np.empty(n)
    for i in range(n):
        t0 = time.perf_counter()
        call()
        us[i] = (time.perf_counter() - t0) * 1e6
    return np.median(us), np.percentile(us, 99)


def run(address):
    with Client(address) as c:
        arm = c.load_model("robots/industrial6.yaml")
        world = c.create_world(arm)
        hold = arm.q_initial
        g = measure(2000, lambda: c.get_state(world))
        s = measure(2000, lambda: c.step(world, 1, targets=hold))
        t0 = time.perf_counter()
        for _ in range(100):
            c.step(world, 100, targets=hold)
        steps = 100 * 100 / (time.perf_counter() - t0)
        t0 = time.perf_counter()
        for _ in range(30):
            c.render(world, width=640, height=480)
        fps = 30 / (time.perf_counter() - t0)
    print(f"klimt serve, Python client, {address}, industrial6")
    print(f"  get_state round trip      median {g[0]:8.1f} us   p99 {g[1]:8.1f} us")
    print(f"  step(1) round trip        median {s[0]:8.1f} us   p99 {s[1]:8.1f} us")
    print(f"  steps/s, step(100) calls  {steps:10.0f}")
    print(f"  640x480 RGB frames/s      {fps:6.1f}")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--address")
    p.add_argument("--cli", default=str(SOURCE / "build" / "klimt"))
    a = p.parse_args()
    if a.address:
        run(a.address)
        return
    with tempfile.TemporaryDirectory() as tmp:
        port_file = pathlib.Path(tmp) / "port"
        proc = subprocess.Popen([a.cli, "serve", "--listen", "127.0.0.1:0", "--port-file", str(port_file),
                                 "--data", str(SOURCE / "assets")], stdout=subprocess.DEVNULL)
        try:
            while not port_file.exists() or not port_file.read_text().strip():
                time.sleep(0.02)
            run(f"127.0.0.1:{port_file.read_text().strip()}")
        finally:
            proc.terminate()
            proc.wait()


if __name__ == "__main__":
    main()
