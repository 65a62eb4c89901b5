#!/usr/bin/env bash
# Installs every system dependency klimt needs from Debian 12 packages.
# Idempotent: packages already present are left as they are.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build ccache pkg-config git
  libeigen3-dev            # linear algebra
  libyaml-cpp-dev          # klimt YAML robot and scene files
  libmuparser-dev          # expressions of dependent joints
  liburdfdom-dev           # URDF reader
  libtinyxml-dev           # walk URDF XML for file order and line numbers
  libcli11-dev             # command line
  nlohmann-json3-dev       # JSON output
  libgtest-dev libgmock-dev  # tests
  libbenchmark-dev         # bench/
  liborocos-kdl-dev libkdl-parser-dev  # peer library for benchmarks and cross-checks
  libbullet-dev libbullet-extras-dev   # physics: btMultiBody (the float64 set, bullet-float64.pc)
  libosmesa6-dev                       # offscreen OpenGL (llvmpipe)
  libassimp-dev                        # meshes: STL, OBJ, DAE, glTF, PLY, X3D
  libcoin-dev zlib1g-dev               # CAD scene graphs: VRML97, VRML 1.0, Open Inventor (Coin3D); gzip'd VRML
  libmeshoptimizer-dev                 # levels of detail for meshes (render)
  libpng-dev                           # PNG images
  libavcodec-dev libavformat-dev libswscale-dev libavutil-dev  # MP4 (H.264) and GIF
  libplplot-dev plplot-driver-cairo    # plots of scene runs (pngcairo)
  libmujoco-dev libmujoco-samples libqhull-dev  # peer simulator for benchmarks
  python3-dev pybind11-dev python3-numpy        # the Python module (python/)
  python3-pytest python3-matplotlib             # its tests (tests/python) and the README's plots
  libopenmpi-dev openmpi-bin                    # klimt sweep over MPI ranks (optional at build time)
  libgrpc++-dev libprotobuf-dev protobuf-compiler protobuf-compiler-grpc  # klimt serve and its C++ client (gRPC; optional at build time)
  python3-grpcio python3-protobuf              # the Python client klimt.client and its test
  chromium                                      # the browser test of report.html (headless)
  clang libclang-rt-14-dev                      # the libFuzzer targets of tests/fuzz (scripts/fuzz.sh): compiler and fuzzer runtime
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
else
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  echo "install-deps: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# npm packages at the versions of web/package-lock.json into web/node_modules (git-ignored):
# gltf-validator 2.0.0-dev.3.10 (the replay test), @google/model-viewer 4.4.0 (the sweep
# report's 3D viewer; CMake copies its bundle into the build). The only network use; none at test time.
# Node.js and npm: this kind of machine ships Node.js 20 with its own npm (not Debian's, whose npm
# package conflicts with it); Debian's are installed only where there is no npm at all.
if ! command -v npm >/dev/null 2>&1; then
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  echo "install-deps: installing nodejs npm"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends nodejs npm
fi
WEB="$(cd "$(dirname "$0")/.." && pwd)/web"
if [ -d "$WEB/node_modules/gltf-validator" ] && [ -d "$WEB/node_modules/@google/model-viewer" ]; then
  echo "install-deps: web/node_modules present"
else
  echo "install-deps: npm ci in web/"
  (cd "$WEB" && npm ci --no-audit --no-fund --loglevel=error)
fi
