#!/usr/bin/env bash
# LAMMPS's bond_style harmonic and ldem's elastic step on the same network, side by side in one
# run, and the table: bars, steps, seconds, bar-updates/s per core, ratio.
#
# Needs LAMMPS (Debian: `apt-get install lammps`; it brings OpenMPI) and a Release build of ldem
# with its benchmarks (`ldem`, `bench/bar_update_bench`). It installs nothing. Not a test.
#
#   bash bench/lammps_compare.sh [--build DIR] [--modules NX NY NZ] [--steps S] [--threads T]
#                                [--rounds R] [--keep DIR]
#
# Defaults: --build build, bar_update_bench's model (--modules 100 100 70: 9.82 M bars), 100 steps,
# 1 thread, 2 rounds.
#
# The network: the box of NX × NY × NZ cubic modules (Lc = 50 µm) of PMMA that bar_update_bench
# builds (tests/test_models.hpp), written by `ldem export-lammps` from the same case as a data file
# (units si, atom_style bond, one harmonic bond per bar with K = EA/(2·L0), r0 = L0). The script
# checks that both sides hold the same number of bars.
#
# LAMMPS: read_data, no pair style (bonds only; pair_style none, with a communication cutoff of
# 2·Lc for the bonds' ghost atoms; special_bonds weights 1, so that no 1-3 and 1-4 neighbour lists
# are built: on this lattice they took 11 GB for 1.4 M atoms), fix nve, a velocity ramp vx = ∓0.025 m/s across x (the bench's
# loading rate), Δt = 1.5e-8 s, no reneighbouring during the run. Timed: its "Loop time" for S
# steps (the bonds, the integration, communication). T threads are T MPI ranks: the Debian LAMMPS
# has no OPENMP package, and bond_style harmonic has no other multi-threaded variant in it.
# ldem: bar_update_bench --threads T --steps S --repeat 1, its "production" time: the full step
# (Rocha bar law on its elastic branch, integration, prescribed motions, ledger every 100 steps).
# The two alternate for R rounds; the table gives every round and the best of each. On a shared
# machine wall times measure the load: the cpu/wall column says how much of its cores each run
# had, and "per CPU second" divides by the CPU time instead (caches are still shared).
set -euo pipefail
cd "$(dirname "$0")/.."

build=build
modules=(100 100 70)
steps=100
threads=1
rounds=2
keep=""
while (($#)); do
  case "$1" in
    --build) build=$2; shift 2 ;;
    --modules) modules=("$2" "$3" "$4"); shift 4 ;;
    --steps) steps=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --rounds) rounds=$2; shift 2 ;;
    --keep) keep=$2; shift 2 ;;
    *) echo "usage: bash bench/lammps_compare.sh [--build DIR] [--modules NX NY NZ] [--steps S] [--threads T] [--rounds R] [--keep DIR]" >&2; exit 2 ;;
  esac
done
ldem=$build/app/ldem
bench=$build/bench/bar_update_bench
for exe in "$ldem" "$bench"; do
  [ -x "$exe" ] || { echo "lammps_compare: $exe not found: build ldem first (README)" >&2; exit 2; }
done
command -v lmp >/dev/null || { echo "lammps_compare: lmp not found: apt-get install lammps" >&2; exit 2; }

if [ -n "$keep" ]; then
  work=$keep
  mkdir -p "$work"
else
  work=$(mktemp -d /tmp/ldem_lammps.XXXXXX)
  trap 'rm -rf "$work"' EXIT
fi
lc=5.0e-5
# tests/test_models.hpp: pmma() and box(NX, NY, NZ) at Lc = 50 µm.
cat >"$work/case.toml" <<EOF
[case]
name = "lammps_compare"
description = "bar_update_bench's box, for LAMMPS"

[lattice]
spacing = $lc
modules = [${modules[0]}, ${modules[1]}, ${modules[2]}]

[material]
young_modulus = 3.24e9
poisson_ratio = 0.25
density = 1190.0
fracture_energy = 352.3
peak_strain = 0.025

[solver]
end_time = 1.0e-6
EOF
echo "exporting ${modules[*]} modules ..."
"$ldem" export-lammps "$work/case.toml" "$work/network.data" | tee "$work/export.txt"
bonds=$(awk '$2 == "bonds" {print $1; exit}' "$work/network.data")

xmax=$(awk -v n="${modules[0]}" -v lc="$lc" 'BEGIN {printf "%.17g", n * lc}')
cat >"$work/in.lammps" <<EOF
units si
atom_style bond
boundary f f f
pair_style none
bond_style harmonic
special_bonds lj/coul 1.0 1.0 1.0
read_data $work/network.data
comm_modify cutoff $(awk -v lc="$lc" 'BEGIN {printf "%.17g", 2 * lc}')
velocity all ramp vx -0.025 0.025 x 0.0 $xmax sum no units box
fix integrate all nve
timestep 1.5e-8
neigh_modify delay 0 every 1000000000 check no
thermo $steps
run $steps
EOF

lammps_run() {
  local log=$1
  if ((threads > 1)); then
    mpirun --allow-run-as-root --oversubscribe -np "$threads" lmp -nocite -log none \
      -in "$work/in.lammps" >"$log" 2>&1
  else
    lmp -nocite -log none -in "$work/in.lammps" >"$log" 2>&1
  fi
  awk '/^Loop time of/ {t = $4} /% CPU use/ {c = $1 / 100} END {if (t != "") printf "%s %.2f\n", t, c}' "$log"
}
ldem_run() {
  local log=$1
  OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive} "$bench" --modules "${modules[@]}" --steps "$steps" \
    --threads "$threads" --repeat 1 >"$log" 2>&1
  sed -n 's/.*T run 1: production \([0-9.]*\) s.*cpu\/wall \([0-9.]*\) .*/\1 \2/p' "$log" | head -1
}

declare -a lt lc_ dt dc
for ((r = 1; r <= rounds; ++r)); do
  echo "round $r: LAMMPS ..."
  read -r lt[r] lc_[r] <<<"$(lammps_run "$work/lammps.$r.log")"
  [ -n "${lt[r]}" ] || { echo "LAMMPS failed:" >&2; tail -20 "$work/lammps.$r.log" >&2; exit 1; }
  echo "round $r: ldem ..."
  read -r dt[r] dc[r] <<<"$(ldem_run "$work/ldem.$r.log")"
  [ -n "${dt[r]}" ] || { echo "bar_update_bench failed:" >&2; tail -20 "$work/ldem.$r.log" >&2; exit 1; }
done
ldem_bars=$(sed -n 's/^bars \([0-9]*\) .*/\1/p' "$work/ldem.1.log")
if [ "$ldem_bars" != "$bonds" ]; then
  echo "lammps_compare: ldem has $ldem_bars bars, the data file $bonds bonds: not the same network" >&2
  exit 1
fi

echo
echo "$(head -1 "$work/lammps.1.log") bond_style harmonic vs ldem (bar_update_bench production step); $threads thread(s); load average $(cut -d' ' -f1-3 /proc/loadavg)"
echo "cpu/wall: CPU time over wall time of the timed loop per thread (LAMMPS: its '% CPU use'); below 0.9 another process had the core"
echo
echo "| code | round | bars | steps | seconds | cpu/wall | bar-updates/s per core | per CPU second | ldem / LAMMPS |"
echo "|---|---|---|---|---|---|---|---|---|"
rate() { awk -v b="$bonds" -v s="$steps" -v t="$1" -v p="$threads" 'BEGIN {printf "%.3e", b * s / t / p}'; }
# Bar-updates per second of CPU time (per thread): what the code does with the core it gets.
cpu_rate() { awk -v b="$bonds" -v s="$steps" -v t="$1" -v c="$2" -v p="$threads" 'BEGIN {printf "%.3e", b * s / (t * c * p)}'; }
best_l=${lt[1]} best_d=${dt[1]}
for ((r = 1; r <= rounds; ++r)); do
  ratio=$(awk -v a="${lt[r]}" -v b="${dt[r]}" 'BEGIN {printf "%.2f", a / b}')
  dcw=$(awk -v c="${dc[r]}" -v p="$threads" 'BEGIN {printf "%.2f", c / p}')
  cpu_ratio=$(awk -v a="${lt[r]}" -v ac="${lc_[r]}" -v b="${dt[r]}" -v bc="$dcw" 'BEGIN {printf "%.2f", a * ac / (b * bc)}')
  echo "| LAMMPS harmonic | $r | $bonds | $steps | ${lt[r]} | ${lc_[r]} | $(rate "${lt[r]}") | $(cpu_rate "${lt[r]}" "${lc_[r]}") | |"
  echo "| ldem | $r | $bonds | $steps | ${dt[r]} | $dcw | $(rate "${dt[r]}") | $(cpu_rate "${dt[r]}" "$dcw") | $ratio (per CPU s: $cpu_ratio) |"
  best_l=$(awk -v a="$best_l" -v b="${lt[r]}" 'BEGIN {print (b < a ? b : a)}')
  best_d=$(awk -v a="$best_d" -v b="${dt[r]}" 'BEGIN {print (b < a ? b : a)}')
done
echo "| LAMMPS harmonic | best | $bonds | $steps | $best_l | | $(rate "$best_l") | | |"
echo "| ldem | best | $bonds | $steps | $best_d | | $(rate "$best_d") | | $(awk -v a="$best_l" -v b="$best_d" 'BEGIN {printf "%.2f", a / b}') |"
