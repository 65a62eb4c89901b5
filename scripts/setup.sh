#!/usr/bin/env bash
# The main job for a new user: install dependencies, build, and run the default job.
# Until scene runs exist, the default job mounts the paper's gripper M1 on M2 (section 3.3 of
# "A General Approach for Modeling Robots") and prints `klimt info` of the assembly.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
./scripts/build.sh
mkdir -p out
build/klimt mount assets/paper/m2.yaml RTCP assets/paper/m1.yaml -o out/m1_on_m2.yaml
build/klimt info out/m1_on_m2.yaml
