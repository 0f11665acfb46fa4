#!/usr/bin/env bash
# Same bits at any rank count (docs/parallel.md): the small notched plate run to fracture by the
# plain ldem and under mpirun -np 1, 2, 3 gives byte-identical energy.csv, fracture.csv,
# reactions.csv and broken_bars.csv and bit-identical results.h5 datasets; the plate loaded by
# applied forces with a probe, at np 2, the same energy.csv and reactions.csv; the particle front
# end, which MPI does not support yet, is refused with exit code 2 (restarts: restart_ranks.sh).
# Usage: same_bits_ranks.sh LDEM MPIEXEC SCRATCH_DIR
set -euo pipefail
# shellcheck source=test_setup.sh
source "$(dirname "$0")/test_setup.sh" "$@"
run=(run "$case_file" --threads 1 --quiet --no-plots)

"$ldem" "${run[@]}" --out "$dir/plain"
broken=$(($(wc -l <"$dir/plain/broken_bars.csv") - 1))
if ((broken < 20)); then
  echo "FAIL: the plain run broke only $broken bars: the test would not cover fracture" >&2
  exit 1
fi
status=0
for np in 1 2 3; do
  "$mpiexec" -np "$np" --oversubscribe "$ldem" "${run[@]}" --out "$dir/np$np" 2>"$dir/np$np.err"
  for f in energy.csv fracture.csv reactions.csv broken_bars.csv; do
    if ! cmp "$dir/plain/$f" "$dir/np$np/$f"; then
      echo "FAIL: -np $np: $f differs from the single-process run" >&2
      status=1
    fi
  done
done
# Applied forces and a probe, no prescribed motion, at np 2.
forces_case="$(dirname "$0")/notched_plate_small_forces.toml"
"$ldem" run "$forces_case" --threads 1 --quiet --no-plots --out "$dir/forces_plain" >/dev/null
"$mpiexec" -np 2 --oversubscribe "$ldem" run "$forces_case" --threads 1 --quiet --no-plots \
  --out "$dir/forces_np2" >/dev/null 2>"$dir/forces_np2.err"
for f in energy.csv reactions.csv; do
  if ! cmp "$dir/forces_plain/$f" "$dir/forces_np2/$f"; then
    echo "FAIL: applied forces, -np 2: $f differs from the single-process run" >&2
    status=1
  fi
done
# Every dataset of results.h5, bit for bit.
/usr/bin/python3 "$(dirname "$0")/same_datasets.py" "$dir/plain" "$dir/np1" "$dir/np2" "$dir/np3" || status=1

# Refused under MPI, on every rank, before anything is written: exit code 2 naming the feature
# (one case here: each refusal costs mpirun's 1.5 s of clean-up after MPI_Abort; the quasi-static
# solver is refused by the same code, driver/run_distributed.cpp; mirror bars: mirror_ranks.sh).
refused() {  # expected text, then the ldem arguments
  local want="$1"
  shift
  local rc=0
  "$mpiexec" -np 2 --oversubscribe "$ldem" "$@" >"$dir/refused.out" 2>"$dir/refused.err" || rc=$?
  if ((rc != 2)) || ! grep -q "$want" "$dir/refused.err"; then
    echo "FAIL: mpirun -np 2 ldem $*: exit $rc, expected 2 and '$want':" >&2
    cat "$dir/refused.err" >&2
    status=1
  fi
}
refused "the particle front end (\[particles\]) is not supported under MPI" \
  run "$(dirname "$0")/../../cases/07_brazilian_particles/case.toml" --quiet --out "$dir/particles"
if [[ -e "$dir/particles" ]]; then
  echo "FAIL: the refused particle run wrote its output folder" >&2
  status=1
fi
exit $status
