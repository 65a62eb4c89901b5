#!/bin/sh
# The installed package as a user meets it (issue 15): installs the build into a temporary prefix,
# checks that exactly the public headers went in and that the installed CLI finds its installed
# scenes, builds examples/cpp against the prefix with find_package(klimt) and runs it, then
# compiles and links through pkg-config (klimt.pc).
# Usage: install_consumer.sh BUILD_DIR SOURCE_DIR LIBDIR ROBOT_FILE
set -eu
build=$1 src=$2 libdir=$3 robot=$4

# A folder of its own, so that ctest -j can run it beside anything; removed however it ends.
tmp=$(mktemp -d "${TMPDIR:-/tmp}/klimt-package.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
prefix=$tmp/prefix
fail() { echo "FAIL: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$prefix" >"$tmp/install.log" || { cat "$tmp/install.log"; fail "cmake --install"; }

for f in bin/klimt "$libdir"/libklimt_core.a "$libdir"/libklimt_sim.a "$libdir"/libklimt_render.a \
         "$libdir"/libklimt_run.a "$libdir"/cmake/klimt/klimtConfig.cmake "$libdir"/cmake/klimt/klimtConfigVersion.cmake \
         "$libdir"/cmake/klimt/klimtTargets.cmake "$libdir"/pkgconfig/klimt.pc share/klimt/scenes/demo.yaml \
         share/klimt/assets/robots/industrial6.yaml; do
  [ -e "$prefix/$f" ] || fail "not installed: $f"
done
# Headers: include/klimt/*.hpp exactly, nothing from src/ or render/.
(cd "$src/include" && ls klimt/*.hpp) >"$tmp/public"
(cd "$prefix" && find . -name '*.h' -o -name '*.hpp' | sed 's|^\./include/||' | sort) >"$tmp/installed"
diff "$tmp/public" "$tmp/installed" || fail "installed headers differ from include/klimt/*.hpp (< public, > installed)"

# The installed CLI's default scene is the installed one (renamed here to tell it from the source
# tree's, the fallback), found from the executable's place; run from a folder without scenes/.
sed 's/^name: demo$/name: installed-demo/' "$prefix/share/klimt/scenes/demo.yaml" >"$tmp/demo.yaml"
mv "$tmp/demo.yaml" "$prefix/share/klimt/scenes/demo.yaml"
(cd "$tmp" && "$prefix/bin/klimt" run --check) >"$tmp/run.txt" || { cat "$tmp/run.txt"; fail "klimt run --check"; }
grep -q "^installed-demo: " "$tmp/run.txt" || fail "klimt run did not take share/klimt/scenes/demo.yaml: $(cat "$tmp/run.txt")"

# find_package(klimt) from the prefix only (no package registry, nothing of the build tree).
cmake -S "$src/examples/cpp" -B "$tmp/example" -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF >"$tmp/configure.log" 2>&1 ||
  { cat "$tmp/configure.log"; fail "configuring examples/cpp against the installed package"; }
grep -q "^klimt_DIR:PATH=$prefix/$libdir/cmake/klimt\$" "$tmp/example/CMakeCache.txt" ||
  fail "klimt was not found in the prefix: $(grep '^klimt_DIR' "$tmp/example/CMakeCache.txt")"
cmake --build "$tmp/example" >"$tmp/build.log" 2>&1 || { cat "$tmp/build.log"; fail "building examples/cpp"; }

status=0
"$tmp/example/klimt-example" "$robot" >"$tmp/out.txt" || status=$?
cat "$tmp/out.txt"
[ "$status" -eq 0 ] || fail "klimt-example exited $status"
grep -q "^robot .*: [1-9][0-9]* independent joints" "$tmp/out.txt" || fail "no 'robot' line"
grep -q "^fk .* at q_initial: " "$tmp/out.txt" || fail "no 'fk' line"
grep -q "^planned 2 motions, " "$tmp/out.txt" || fail "no 'planned 2 motions' line"
grep -q "^simulated .* steps: max tracking error " "$tmp/out.txt" || fail "no 'simulated' line"

# pkg-config: the flags compile a public header, and the libraries link the example's object.
export PKG_CONFIG_PATH="$prefix/$libdir/pkgconfig"
flags=$(pkg-config --cflags --libs klimt) || fail "pkg-config --cflags --libs klimt"
echo "pkg-config: $flags"
echo '#include <klimt/sim.hpp>' | c++ -std=c++20 -fsyntax-only -x c++ - $(pkg-config --cflags klimt) ||
  fail "compiling <klimt/sim.hpp> with pkg-config --cflags klimt"
c++ "$tmp/example/CMakeFiles/klimt-example.dir/main.cpp.o" -o "$tmp/example-pc" $(pkg-config --libs klimt) ||
  fail "linking with pkg-config --libs klimt"
"$tmp/example-pc" "$robot" >/dev/null || fail "the example linked through pkg-config exited $?"
echo "package ok"
