#!/usr/bin/env bash
# Side by side on one machine: the DEM on 2 MPI ranks against 2 threads of one process and
# against LAMMPS on 2 ranks (the peers' dense bed, ../shared/peers/lammps), weak scaling from
# 1 to 2 ranks, and the cost of one message (the communication model's inputs).
# Needs: bash scripts/install-mpi.sh; apt-get install -y lammps python3.
# Usage: REPS=2 bash benches/compare_mpi.sh [workdir]
set -euo pipefail
FEATURES=mpi source "$(dirname "$0")/peer_bed.sh" "${1:-}" /tmp/sheetflow_mpi 2
mpi="mpirun -np 2 --bind-to core"
field() { awk -v key="$1" '{for (i = 1; i <= NF; i++) { split($i, kv, "="); if (kv[1] == key) print kv[2] }}'; }
: > rates.txt
for rep in $(seq "$reps"); do
  lmp -in in.bench.lmp -var nrun 3000 -log log.np1 > /dev/null
  echo "lammps_1rank $(lammps_rate log.np1)" >> rates.txt
  $mpi lmp -in in.bench.lmp -var nrun 3000 -log log.np2 > /dev/null 2>&1
  echo "lammps_2ranks $(lammps_rate log.np2)" >> rates.txt
  "$sheetflow" bench dem --threads 1 --max-particles 20000 | tail -1 | tee -a bench.txt |
    field particle_steps_per_s | sed 's/^/sheetflow_1thread /' >> rates.txt
  "$sheetflow" bench dem --threads 2 --max-particles 20000 | tail -1 | tee -a bench.txt |
    field particle_steps_per_s | sed 's/^/sheetflow_2threads /' >> rates.txt
  $mpi "$sheetflow" bench dem --threads 1 --max-particles 20000 | tail -1 | tee -a bench.txt |
    field particle_steps_per_s | sed 's/^/sheetflow_2ranks /' >> rates.txt
  "$sheetflow" bench ranks --weak --threads 1 | tee -a bench.txt | grep case=sheared |
    field particle_steps_per_s | sed 's/^/weak_sheared_1rank /' >> rates.txt
  $mpi "$sheetflow" bench ranks --weak --threads 1 | tee -a bench.txt | grep case=sheared |
    field particle_steps_per_s | sed 's/^/weak_sheared_2ranks /' >> rates.txt
done
$mpi "$sheetflow" bench messages | tee messages.txt
echo "particle-steps/s, best of $reps (the peer bed: 20 000 grains; weak: 10^4 grains per rank):"
sort -k1,1 -k2,2g rates.txt | awk '{ best[$1] = $2 } END { for (n in best) printf "%-22s %.3e\n", n, best[n] }' | sort
best() { grep "^$1 " rates.txt | sort -k2,2g | tail -1 | awk '{print $2}'; }
awk -v r="$(best sheetflow_2ranks)" -v t="$(best sheetflow_2threads)" -v l="$(best lammps_2ranks)" \
  -v w1="$(best weak_sheared_1rank)" -v w2="$(best weak_sheared_2ranks)" 'BEGIN {
  printf "2 ranks / 2 threads: %.2f\n2 ranks / LAMMPS 2 ranks: %.2f\n", r / t, r / l
  printf "weak scaling 1 -> 2 ranks (sheared bed): efficiency %.2f\n", w2 / (2 * w1) }'
