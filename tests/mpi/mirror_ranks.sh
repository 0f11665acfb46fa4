#!/usr/bin/env bash
# Symmetry planes under MPI, same bits at any rank count (docs/parallel.md): the small half plate
# with two mirror planes (tests/mpi/half_plate_small.toml: one across the slab axis, its mirror
# bars all on rank 0, one along it, its mirror bars on every rank and the mirror group's owner
# receiving the others' mirror nodes as halo) run to fracture by the plain ldem and under
# mpirun -np 1, 2, 3 gives byte-identical energy.csv, fracture.csv, reactions.csv and
# broken_bars.csv and bit-identical results.h5 datasets.
# Usage: mirror_ranks.sh LDEM MPIEXEC SCRATCH_DIR
set -euo pipefail
# shellcheck source=test_setup.sh
source "$(dirname "$0")/test_setup.sh" "$@"
case_file="$(dirname "$0")/half_plate_small.toml"
status=0
compare() {  # label, reference folder, folder
  for f in energy.csv fracture.csv reactions.csv broken_bars.csv; do
    if ! cmp "$2/$f" "$3/$f"; then
      echo "FAIL: $1: $f differs from the single-process run" >&2
      status=1
    fi
  done
}
run_case() {  # label, np (0: plain, without mpirun)
  local label="$1" np="$2"
  local args=(run "$case_file" --threads 1 --quiet --no-plots --out "$dir/$label")
  local rc=0
  if ((np == 0)); then
    "$ldem" "${args[@]}" >/dev/null 2>"$dir/$label.err" || rc=$?
  else
    "$mpiexec" -np "$np" --oversubscribe "$ldem" "${args[@]}" >/dev/null 2>"$dir/$label.err" ||
      rc=$?
  fi
  if ((rc != 0)); then
    echo "FAIL: $label: ldem exited with $rc:" >&2
    cat "$dir/$label.err" >&2
    exit 1
  fi
}
check_fracture() {  # folder: the run must break bars beyond the notch's, or the test covers none
  local broken
  broken=$(($(wc -l <"$1/broken_bars.csv") - 1))
  if ((broken < 20)); then
    echo "FAIL: $1 broke only $broken bars: the test would not cover fracture" >&2
    exit 1
  fi
}

# The four runs at once: mpirun's start (about 1 s) is mostly waiting.
pids=()
run_case plain 0 &
pids+=($!)
for np in 1 2 3; do
  run_case "np$np" "$np" &
  pids+=($!)
done
for pid in "${pids[@]}"; do wait "$pid" || exit 1; done
check_fracture "$dir/plain"
for np in 1 2 3; do compare "-np $np" "$dir/plain" "$dir/np$np"; done
# Every dataset of results.h5, bit for bit (one Python for the three: its start costs 0.2 s).
/usr/bin/python3 "$(dirname "$0")/same_datasets.py" "$dir/plain" "$dir/np1" "$dir/np2" "$dir/np3" || status=1
((status == 0)) && echo "mirror planes: same bits at np 1, 2, 3"
exit $status
