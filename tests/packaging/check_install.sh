#!/usr/bin/env bash
# Installs the build tree into a temporary prefix, then builds and runs consumers against it: a
# C++-only CMake project (project(c CXX)) with find_package(xmrsim 0.2 COMPONENTS compensator)
# and with find_package(xmrsim 0.2) (the whole installation; with the simulator, an HDF5 log
# written and read back), the refusals of an unknown and a missing component, and a C99
# program that includes only the installed core header (<xmrsim/compensator/...>). Also checks the install layout: every header under
# <prefix>/include/xmrsim/, the binary, the plot scripts and the scenarios.
# Usage: check_install.sh BUILD_DIR SOURCE_DIR [expect-simulator: 1|0]
set -euo pipefail
build=$1 src=$2 sim=${3:-1}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# Runs a step quietly; on failure prints what it said.
step() { "$@" >"$work/step.log" 2>&1 || { echo "FAIL: $*"; cat "$work/step.log"; exit 1; }; }
prefix=$work/prefix
step cmake --install "$build" --prefix "$prefix"
# One project prefix: nothing but xmrsim/ under include/.
extra=$(ls "$prefix/include" | grep -v '^xmrsim$' || true)
[ -z "$extra" ] || { echo "FAIL: include/ holds more than xmrsim/: $extra"; exit 1; }
for f in include/xmrsim/compensator/lagging_domain.h include/xmrsim/compensator/lagging_domain_core.h \
         include/xmrsim/compensator/batch/batch.h include/xmrsim/common/version.h \
         lib/cmake/xmrsim/xmrsimConfig.cmake lib/cmake/xmrsim/xmrsimConfigVersion.cmake; do
  [ -f "$prefix/$f" ] || { echo "FAIL: $f not installed"; exit 1; }
done
if [ "$sim" = 1 ]; then
  for f in bin/xmrsim share/xmrsim/tools/plot_run.py share/xmrsim/scenarios/amr_default.yaml \
           include/xmrsim/sim/pipeline.h include/xmrsim/io/hdf5_dataset.h; do
    [ -e "$prefix/$f" ] || { echo "FAIL: $f not installed"; exit 1; }
  done
  # The installed binary finds its plot scripts beside itself, not in the source tree.
  (cd "$work" && "$prefix/bin/xmrsim" run "$prefix/share/xmrsim/scenarios/rotating_amr.yaml" \
     -o "$work/run" >/dev/null)
  [ -f "$work/run/report.json" ] || { echo "FAIL: installed run wrote no report"; exit 1; }
  # The lot plot's data, and the Python module where Debian's python3 finds it (when built).
  [ -f "$prefix/share/xmrsim/tools/data/paper_table_a1_amr.csv" ] ||
    { echo "FAIL: tools/data not installed"; exit 1; }
  mod=$(ls "$build"/python/xmrsim*.so 2>/dev/null || true)
  if [ -n "$mod" ]; then
    site="$prefix/lib/python3/dist-packages"
    ls "$site"/xmrsim*.so > /dev/null 2>&1 || { echo "FAIL: the Python module not in $site"; exit 1; }
    (cd "$work" && PYTHONPATH="$site" /usr/bin/python3 -c \
      "import xmrsim, os; assert xmrsim.__file__.startswith('$site'), xmrsim.__file__") ||
      { echo "FAIL: the installed Python module does not import"; exit 1; }
  fi
fi
gen=()
command -v ninja >/dev/null && gen=(-G Ninja)
# consumer NAME [cmake args]: configures and builds tests/packaging/consumer as NAME.
consumer() {
  local name=$1; shift
  step cmake -S "$src/tests/packaging/consumer" -B "$work/$name" "${gen[@]}" \
       -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release "$@"
  step cmake --build "$work/$name"
}
# A C++-only project (project(c CXX)) with COMPONENTS, and without (the whole installation:
# with the simulator, I/O and HDF5 too).
consumer with_components -DXMR_COMPONENTS=compensator
"$work/with_components/app"
consumer whole
"$work/whole/app"
if [ "$sim" = 1 ]; then
  [ -x "$work/whole/io_app" ] || { echo "FAIL: the whole package has no io component"; exit 1; }
  "$work/whole/io_app" "$work/consumer_log.h5"
  refused=(bogus)
else
  refused=(bogus io)
fi
# An unknown component, and (compensator-only) one this installation lacks: the search fails
# with a message naming it and the valid ones.
for bad in "${refused[@]}"; do
  if cmake -S "$src/tests/packaging/consumer" -B "$work/bad_$bad" "${gen[@]}" \
       -DCMAKE_PREFIX_PATH="$prefix" -DXMR_COMPONENTS="$bad" >"$work/bad.log" 2>&1; then
    echo "FAIL: find_package(xmrsim COMPONENTS $bad) succeeded"; exit 1
  fi
  said=$(tr -s ' \n' ' ' < "$work/bad.log")  # CMake wraps the message
  grep -qE "component '$bad' is [^;]*; the components of this installation are: [a-z_, ]*compensator" \
       <<<"$said" || { echo "FAIL: COMPONENTS $bad: no message naming it and the valid list"
                       cat "$work/bad.log"; exit 1; }
  grep -oE "xmrsim: component '$bad'[^;]*; [a-z ]*: [a-z_, ]*" <<<"$said"
done
step cmake -S "$src/tests/packaging/core_consumer" -B "$work/core" "${gen[@]}" \
     -DXMRSIM_INCLUDE_DIR="$prefix/include"
step cmake --build "$work/core"
"$work/core/core"
echo "install and consumers: ok"
