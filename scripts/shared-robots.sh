# Sourced by build.sh and test.sh: finds the shared real robots (test data, never copied into
# the project) and sets ROBOTS_ARG for CMake. Order: $KLIMT_SHARED_ROBOTS; shared/robots in the
# checkout's parent or any folder above it; then the same beside the repository this one was
# cloned from (a local clone). Found nowhere: CMake's default (../shared/robots) stands, and the
# test stage fails with a message naming the folder it looked in.
ROBOTS_ARG=()
robots_dir="${KLIMT_SHARED_ROBOTS:-}"
klimt_find_robots_above() {
  local d
  d=$(cd "$1" 2>/dev/null && pwd) || return 0
  while [ "$d" != "/" ] && [ -n "$d" ]; do
    d=$(dirname "$d")
    if [ -f "$d/shared/robots/README.md" ]; then
      echo "$d/shared/robots"
      return 0
    fi
  done
}
if [ -z "$robots_dir" ]; then
  robots_dir=$(klimt_find_robots_above .)
fi
if [ -z "$robots_dir" ]; then
  origin=$(git config --get remote.origin.url 2>/dev/null || true)
  if [ -n "$origin" ] && [ -d "$origin" ]; then
    robots_dir=$(klimt_find_robots_above "$origin")
  fi
fi
# An if, not `[ ... ] && ...`: the status of a sourced file's last command is the status of the
# `.` command itself, and under `set -e` a false test there ended build.sh silently (stop 8's CI).
if [ -n "$robots_dir" ]; then
  ROBOTS_ARG=(-DKLIMT_SHARED_ROBOTS="$robots_dir")
fi
