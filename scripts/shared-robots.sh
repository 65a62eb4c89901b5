# Sourced by build.sh and test.sh: finds the shared real robots (test data, never copied into
# the project) and sets ROBOTS_ARG for CMake. Order: $KLIMT_SHARED_ROBOTS, ../shared/robots
# beside the checkout, then beside the repository this one was cloned from (a local clone).
ROBOTS_ARG=()
robots_dir="${KLIMT_SHARED_ROBOTS:-}"
if [ -z "$robots_dir" ] && [ ! -f ../shared/robots/README.md ]; then
  origin=$(git config --get remote.origin.url 2>/dev/null || true)
  if [ -n "$origin" ] && [ -f "$origin/../shared/robots/README.md" ]; then
    robots_dir=$(cd "$origin/../shared/robots" && pwd)
  fi
fi
[ -n "$robots_dir" ] && ROBOTS_ARG=(-DKLIMT_SHARED_ROBOTS="$robots_dir")
