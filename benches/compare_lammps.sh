#!/usr/bin/env bash
# DEM throughput side by side: LAMMPS on the peers' dense bed (../shared/peers/lammps), then
# `sheetflow bench dem`, one after the other on the same machine, REPS times in turn.
# Needs: apt-get install -y lammps python3. Usage: REPS=3 bash benches/compare_lammps.sh [workdir]
# This VM's timings scatter by up to 30 % from run to run (other guests on the host), so each
# program is run REPS times, interleaved, and the best and the median rate of each are printed.
set -euo pipefail
source "$(dirname "$0")/peer_bed.sh" "${1:-}" /tmp/sheetflow_vs_lammps 3
: > rates.txt
for rep in $(seq "$reps"); do
  lmp -in in.bench.lmp -var nrun 3000 -log log.np1 > /dev/null
  echo "lammps_1 $(lammps_rate log.np1)" >> rates.txt
  mpirun -np 2 --bind-to core lmp -in in.bench.lmp -var nrun 3000 -log log.np2 > /dev/null 2>&1 \
    && echo "lammps_2 $(lammps_rate log.np2)" >> rates.txt
  for threads in 1 2; do
    "$sheetflow" bench dem --threads "$threads" | tee -a bench_dem.txt | awk -v t="$threads" \
      '{for (i = 1; i <= NF; i++) { split($i, kv, "="); v[kv[1]] = kv[2] }
        print "sheetflow_" t "_" v["particles"], v["particle_steps_per_s"]}' >> rates.txt
  done
done
echo "particle-steps/s over $reps runs (LAMMPS: 20000 grains; sheetflow: 10^4, 2x10^4, 10^5, 10^6):"
sort -k1,1 -k2,2g rates.txt | awk '
  { rates[$1] = rates[$1] " " $2; count[$1]++ }
  END { for (name in rates) { n = split(substr(rates[name], 2), r, " ");
          printf "%-26s best %.3e  median %.3e  (%d runs)\n", name, r[n], r[int((n + 1) / 2)], n } }' \
  | sort
best() { grep "^$1 " rates.txt | sort -k2,2g | tail -1 | awk '{print $2}'; }
for threads in 1 2; do
  for grains in 20000 10000; do
    awk -v s="$(best sheetflow_${threads}_${grains})" -v l="$(best lammps_${threads})" \
      -v t="$threads" -v n="$grains" \
      'BEGIN { printf "best sheetflow (%s grains) / best LAMMPS, %s thread(s)/rank(s): %.2f\n", n, t, s / l }'
  done
done
