#!/usr/bin/env bash
# Configures and builds the compensator alone (-DXMR_BUILD_SIMULATOR=OFF) with every heavy
# package made unfindable (CMAKE_DISABLE_FIND_PACKAGE_*): a configure that searched for one of
# them would fail. Then checks the cache for traces of a search and installs the result for the
# consumers. Usage: check_compensator_only.sh SOURCE_DIR
set -euo pipefail
src=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
heavy=(Eigen3 SUNDIALS Ceres HDF5 yaml-cpp CLI11 nlohmann_json GTest benchmark glog MPI pybind11)
args=()
for p in "${heavy[@]}"; do args+=("-DCMAKE_DISABLE_FIND_PACKAGE_$p=ON"); done
gen=()
command -v ninja >/dev/null && gen=(-G Ninja)
cmake -S "$src" -B "$work/build" "${gen[@]}" -DCMAKE_BUILD_TYPE=Release \
      -DXMR_BUILD_SIMULATOR=OFF -DXMR_BUILD_TESTS=OFF -DXMR_BUILD_BENCH=OFF "${args[@]}" \
      >"$work/configure.log"
for p in "${heavy[@]}"; do
  if grep -q "^${p}_DIR:" "$work/build/CMakeCache.txt"; then
    echo "FAIL: the compensator-only configure searched for $p"; exit 1
  fi
done
cmake --build "$work/build" -j 2 >/dev/null
targets=$(cmake --build "$work/build" --target help | grep -o 'xmr_[a-z_]*' | sort -u | tr '\n' ' ')
echo "built: $targets"
case "$targets" in *xmr_sim\ *|*xmr_io*|*xmr_fitting*) echo "FAIL: simulator targets built"; exit 1;; esac
bash "$src/tests/packaging/check_install.sh" "$work/build" "$src" 0
echo "compensator-only configure: ok"
