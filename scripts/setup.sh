#!/usr/bin/env bash
# The main job for a new user: install dependencies, build, and run the default job: the demo
# scene (scenes/demo.yaml: an industrial arm with the four-finger gripper picks and places a
# box), which writes out/demo/video.mp4, plots, trajectory.csv and report.json.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
./scripts/build.sh
build/klimt run
