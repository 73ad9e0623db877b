#!/usr/bin/env bash
# A sweep gives the same sweep.csv with -j 1, -j 2 and `mpirun -n 2`, and a sweep killed halfway
# and resumed gives the same file as an uninterrupted one (issue 18).
# usage: sweep_resume.sh XMRSIM SOURCE_DIR WORK_DIR [MPIEXEC]
set -euo pipefail
X=$1 SRC=$2 W=$3 MPIEXEC=${4:-}
rm -rf "$W"
mkdir -p "$W"
# amr_default's strips on a coarse quadrature (a fifth of the cells), their H_K sampled.
ARGS=(sweep "$SRC/scenarios/amr_default.yaml" --set film.edge_nodes=32 --set film.end_nodes=8
      --set scale.distance_mm=1.2:2.4:4 --sample film.hk_median_mT='lognormal(0.5,0.1)' --count 3
      --plot-format svg)  # not -q: the resumed run's summary is read below
fail() { echo "FAIL: $*" >&2; exit 1; }

"$X" "${ARGS[@]}" -j 1 -o "$W/j1" > /dev/null
"$X" "${ARGS[@]}" -j 2 -o "$W/j2" > /dev/null
cmp "$W/j1/sweep.csv" "$W/j2/sweep.csv" || fail "-j 1 and -j 2 differ"
echo "-j 1 and -j 2: identical ($(($(wc -l < "$W/j1/sweep.csv") - 1)) points)"

# Killed with SIGKILL after 4 points (none of the process's own clean-up runs), then resumed.
# The command runs in its own session and the signal goes to every process in that session, as a
# batch scheduler signals a whole job: the launcher and every rank at once. (mpirun puts each rank
# in a process group of its own, and signalled alone it takes about a second to pass SIGTERM on:
# a fast sweep finished all its points meanwhile.)
session_pids() {  # the processes whose session is $1, read from /proc/PID/stat
  local f line state ppid pgrp sid
  for f in /proc/[0-9]*/stat; do
    { read -r line < "$f"; } 2> /dev/null || continue  # a builtin: no process per file
    read -r state ppid pgrp sid _ <<< "${line##*) }"  # after the name, which may hold spaces
    [ "$sid" = "$1" ] && echo "${f//[^0-9]/}"
  done
  return 0
}
kill_after() {  # kill_after SIGNAL POINTS CHECKPOINT_GLOB COMMAND...
  local sig=$1 want=$2 glob=$3
  shift 3
  setsid "$@" > /dev/null 2>&1 &
  local pid=$! n=0
  for _ in $(seq 1 1200); do  # up to 120 s
    n=$(cat $glob 2> /dev/null | grep -vc '^#' || true)
    [ "$n" -ge "$want" ] && break
    kill -0 $pid 2> /dev/null || break
    sleep 0.1
  done
  kill -s "$sig" $(session_pids $pid) 2> /dev/null || true
  wait $pid 2> /dev/null || true
}
kill_after KILL 4 "$W/k/sweep_checkpoint_*.csv" "$X" "${ARGS[@]}" -j 1 -o "$W/k"
[ ! -e "$W/k/sweep.csv" ] || fail "a killed sweep wrote sweep.csv"
finished=$(cat "$W"/k/sweep_checkpoint_*.csv | grep -vc '^#')
[ "$finished" -ge 4 ] && [ "$finished" -lt 12 ] || fail "killed after $finished points"
# Without --resume the checkpoint is not lost silently; another sweep's definition is refused.
if "$X" "${ARGS[@]}" -j 1 -o "$W/k" 2> "$W/err"; then fail "a fresh sweep ran over a checkpoint"; fi
grep -q "checkpoint of an interrupted sweep; expected --resume" "$W/err" || fail "$(cat "$W/err")"
if "$X" "${ARGS[@]}" --set motion.validation.moves=10 -j 1 --resume -o "$W/k" 2> "$W/err"; then
  fail "a different sweep resumed the checkpoint"
fi
grep -q "belongs to another sweep" "$W/err" || fail "$(cat "$W/err")"
# A damaged checkpoint line is named, not guessed at.
cp -r "$W/k" "$W/bad"
printf '\n3,zz,0,0,ok\n' >> "$W/bad/sweep_checkpoint_0.csv"  # after any line cut short
if "$X" "${ARGS[@]}" -j 1 --resume -o "$W/bad" 2> "$W/err"; then fail "a damaged checkpoint resumed"; fi
grep -q "sweep_checkpoint_0.csv:[0-9]*: '.*'; expected INDEX,HME_BEFORE" "$W/err" ||
  fail "$(cat "$W/err")"
"$X" "${ARGS[@]}" -j 2 --resume -o "$W/k" > "$W/out"
grep -q "($finished from the checkpoint)" "$W/out" || fail "$(cat "$W/out")"
cmp "$W/j1/sweep.csv" "$W/k/sweep.csv" || fail "the resumed sweep differs"
! ls "$W"/k/sweep_checkpoint_* > /dev/null 2>&1 || fail "checkpoints left after the sweep"
echo "killed after $finished points and resumed: identical"

if [ -n "$MPIEXEC" ]; then
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
  "$MPIEXEC" -n 2 "$X" "${ARGS[@]}" -j 1 -o "$W/m" > /dev/null
  cmp "$W/j1/sweep.csv" "$W/m/sweep.csv" || fail "mpirun -n 2 differs"
  echo "mpirun -n 2: identical"
  # Two ranks interrupted (SIGTERM to the job, as a batch scheduler does), resumed by one.
  kill_after TERM 4 "$W/mk/sweep_checkpoint_*.csv" "$MPIEXEC" -n 2 "$X" "${ARGS[@]}" -j 1 -o "$W/mk"
  [ ! -e "$W/mk/sweep.csv" ] || fail "an interrupted MPI sweep wrote sweep.csv"
  finished=$(cat "$W"/mk/sweep_checkpoint_*.csv | grep -vc '^#')
  "$X" "${ARGS[@]}" -j 2 --resume -o "$W/mk" > /dev/null
  cmp "$W/j1/sweep.csv" "$W/mk/sweep.csv" || fail "the MPI sweep resumed by one process differs"
  echo "mpirun -n 2 interrupted after $finished points, resumed by one process: identical"
fi
