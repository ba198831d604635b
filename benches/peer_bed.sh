# Sourced by the benchmark scripts: the LAMMPS peer bed (../shared/peers/lammps) settled in the
# work directory `$1` (default `$2`), sheetflow built with the cargo features `$FEATURES`, and
# the helpers both scripts use. Leaves the shell in the work directory with `$here`, `$peers`,
# `$sheetflow` and `$reps` (REPS, default `$3`) set.
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
peers="$here/../shared/peers"
work=${1:-$2}
reps=${REPS:-$3}
mkdir -p "$work"
cp "$peers"/lammps/*.lmp "$work"/
cd "$here"
cargo build --release --quiet ${FEATURES:+--features "$FEATURES"}
sheetflow="$here/target/release/sheetflow"
cd "$work"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_NUM_THREADS=1
# Particle-steps per second of a LAMMPS log's last loop.
lammps_rate() { grep "^Loop time" "$1" | tail -1 | awk '{printf "%.4e\n", $9*$12/$4}'; }
if [ ! -f bed.restart ]; then
  python3 "$peers/gen_init.py" 20000 init.data
  lmp -in in.settle.lmp -log log.settle > /dev/null
fi
