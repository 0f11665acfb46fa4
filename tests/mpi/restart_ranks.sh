#!/usr/bin/env bash
# Checkpoints under MPI, and a restart on any rank count (docs/parallel.md): the small notched
# plate, with a checkpoint after every snapshot, is stopped at np 2 by a SIGTERM to rank 1 alone
# (exit code 3, rank 0 writes the checkpoint at the step all ranks agreed on), then continued at
# np 3 and by the plain ldem; the checkpoint of the plain run is continued at np 2.  The np 3 run's
# checkpoint at its snapshot of step 142 holds the plain run's state there.  Each ends with
# energy.csv, fracture.csv, reactions.csv, broken_bars.csv and every results.h5 dataset
# byte-identical to the uninterrupted plain run.
# Usage: restart_ranks.sh LDEM MPIEXEC SCRATCH_DIR
set -euo pipefail
# shellcheck source=test_setup.sh
source "$(dirname "$0")/test_setup.sh" "$@"
# A checkpoint after every snapshot, one snapshot at 2.1 µs of the 4 µs (step 142 of 271, after
# the first break at 1.97 µs and before the other 42): the plain run's checkpoint is mid-run.
# Every run has the same overrides (a restart must: they are part of the run's identity).
run=(run "$case_file" --threads 1 --quiet --no-plots --set output.snapshot_interval=2.1e-6
  --set output.checkpoint_wall_seconds=1e-9)
status=0
fail() {
  echo "FAIL: $*" >&2
  status=1
}
"$ldem" "${run[@]}" --out "$dir/plain" >/dev/null

# np 2, SIGTERM to rank 1 alone as soon as it catches SIGTERM (its handler, installed before
# the model is built: bit 15 of SigCgt in /proc/PID/status), so that it comes before the run's
# 271 steps are done even on a loaded machine.  Rank 0 gets none: the ranks agree on the stop.  Each
# rank's exit code is recorded by a wrapper, with mpirun told not to end the job at the first
# non-zero one (its clean-up would add 2 s).
# shellcheck disable=SC2016 # (expanded by the wrapper shell, not here)
OMPI_MCA_orte_abort_on_non_zero_status=0 "$mpiexec" -np 2 --oversubscribe bash -c \
  'rc=0; "$@" || rc=$?; echo $rc >"$0.rc$OMPI_COMM_WORLD_RANK"' "$dir/np2" \
  "$ldem" "${run[@]}" --out "$dir/np2" >/dev/null 2>"$dir/np2.err" &
launcher=$!
catches_sigterm() {
  local mask
  mask=$(awk '/^SigCgt:/ {print $2}' "/proc/$1/status" 2>/dev/null) || return 1
  [[ -n "$mask" ]] && (((16#$mask >> 14) & 1))
}
signalled=0
for _ in $(seq 2000); do
  for wrapper in $(pgrep -P "$launcher"); do
    if tr '\0' '\n' <"/proc/$wrapper/environ" 2>/dev/null | grep -qx 'OMPI_COMM_WORLD_RANK=1'; then
      for pid in $(pgrep -P "$wrapper"); do
        if catches_sigterm "$pid"; then kill -TERM "$pid" && signalled=1; fi
      done
    fi
  done
  ((signalled == 0)) || break
  kill -0 "$launcher" 2>/dev/null || break
  sleep 0.005
done
wait "$launcher" || true
if ((signalled == 0)); then
  fail "rank 1 of the np 2 run was not found to signal"
fi
for r in 0 1; do
  rc=$(cat "$dir/np2.rc$r" 2>/dev/null || echo none)
  [[ "$rc" == 3 ]] || fail "np 2 after SIGTERM to rank 1: rank $r exited with $rc, expected 3"
done
grep -q '"status": "interrupted"' "$dir/np2/summary.json" ||
  fail "np 2 after SIGTERM to rank 1: summary.json does not say interrupted"

# The interrupted np 2 run continued at np 3 and by the plain ldem; the plain run's checkpoint
# (step 142) continued at np 2.  The outputs the copies hold past their checkpoint are damaged
# first, so that only a restart that rewrites them passes.
cp -r "$dir/np2" "$dir/np2_to_np3"
cp -r "$dir/np2" "$dir/np2_to_plain"
cp -r "$dir/plain" "$dir/plain_to_np2"
for d in np2_to_np3 np2_to_plain plain_to_np2; do
  rm -f "$dir/$d/fracture.csv" "$dir/$d/broken_bars.csv"
  echo "not a row" >>"$dir/$d/energy.csv"
done
"$mpiexec" -np 3 --oversubscribe "$ldem" "${run[@]}" --restart "$dir/np2_to_np3" >/dev/null \
  2>"$dir/np3.err" || fail "the restart at np 3 failed: $(cat "$dir/np3.err")"
"$ldem" "${run[@]}" --restart "$dir/np2_to_plain" >/dev/null ||
  fail "the plain restart of the np 2 checkpoint failed"
"$mpiexec" -np 2 --oversubscribe "$ldem" "${run[@]}" --restart "$dir/plain_to_np2" >/dev/null \
  2>"$dir/p2.err" || fail "the restart at np 2 of the plain checkpoint failed: $(cat "$dir/p2.err")"
for d in np2_to_np3 np2_to_plain plain_to_np2; do
  for f in energy.csv fracture.csv reactions.csv broken_bars.csv; do
    cmp "$dir/plain/$f" "$dir/$d/$f" || fail "$d: $f differs from the uninterrupted run"
  done
done
/usr/bin/python3 - "$dir" <<'PY' || status=1
import sys
import h5py

root = sys.argv[1]
# The checkpoints continued from: the plain run's at its snapshot of step 142, the np 2 run's at
# the step it stopped at, before its end (step 271).
def step(d):
    with h5py.File(f"{root}/{d}/checkpoint.h5", "r") as f:
        return int(f["state/step"][()])
if step("plain") != 142:
    sys.exit(f"FAIL: the plain run's last checkpoint is at step {step('plain')}, not 142")
if not 0 < step("np2") < 271:
    sys.exit(f"FAIL: the np 2 run's checkpoint is at step {step('np2')}: the signal came too late")
# A checkpoint at the interval under MPI: the np 3 run, continued from before step 142, wrote one
# after its snapshot there (rank 0's gathered state); it must hold the plain run's state at that
# step, every value.
if step("np2") < 142:
    if step("np2_to_np3") != 142:
        sys.exit(f"FAIL: the np 3 run's last checkpoint is at step {step('np2_to_np3')}, not 142")
    with h5py.File(f"{root}/plain/checkpoint.h5", "r") as ref, \
         h5py.File(f"{root}/np2_to_np3/checkpoint.h5", "r") as got:
        state = []
        ref["state"].visititems(lambda n, o: state.append(n) if isinstance(o, h5py.Dataset) else None)
        for n in state:
            if ref["state"][n][()].tobytes() != got["state"][n][()].tobytes():
                sys.exit(f"FAIL: the np 3 checkpoint at step 142: /state/{n} differs from the plain run's")
else:
    print(f"note: np 2 stopped after step 142: the interval checkpoint under MPI not compared")
print(f"np 2 stopped by SIGTERM to rank 1 at step {step('np2')}; restarted np 2 -> 3, np 2 -> plain, "
      "plain (step 142) -> np 2")
PY
/usr/bin/python3 "$(dirname "$0")/same_datasets.py" "$dir/plain" "$dir/np2_to_np3" "$dir/np2_to_plain" \
  "$dir/plain_to_np2" || status=1
exit $status
