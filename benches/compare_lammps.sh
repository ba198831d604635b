#!/usr/bin/env bash
# DEM throughput side by side: LAMMPS on the peers' dense bed (../shared/peers/lammps), then
# `sheetflow bench dem`, one after the other on the same machine (issue 3).
# Needs: apt-get install -y lammps python3. Usage: bash benches/compare_lammps.sh [workdir]
# Check `uptime` first: other jobs on the 2 cores spoil the figures; repeat runs scatter ~15 %.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
peers="$here/../shared/peers"
work=${1:-/tmp/sheetflow_vs_lammps}
mkdir -p "$work"
cp "$peers"/lammps/*.lmp "$work"/
cd "$work"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_NUM_THREADS=1
rate() { grep "^Loop time" "$1" | tail -1 | awk '{printf "%.3e particle-steps/s (%s procs, %s steps, %s atoms)\n", $9*$12/$4, $6, $9, $12}'; }
if [ ! -f bed.restart ]; then
  python3 "$peers/gen_init.py" 20000 init.data
  lmp -in in.settle.lmp -log log.settle > /dev/null
fi
lmp -in in.bench.lmp -var nrun 3000 -log log.np1 > /dev/null
echo "lammps np=1: $(rate log.np1)"
mpirun -np 2 --bind-to core lmp -in in.bench.lmp -var nrun 3000 -log log.np2 > /dev/null 2>&1 \
  && echo "lammps np=2: $(rate log.np2)"
cd "$here"
cargo build --release --quiet
./target/release/sheetflow bench dem --threads 1
./target/release/sheetflow bench dem --threads 2
