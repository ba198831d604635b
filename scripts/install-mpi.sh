#!/usr/bin/env bash
# Install what the cargo feature `mpi` needs on Debian or Ubuntu: OpenMPI (library, headers,
# mpirun) and libclang (the `mpi` crate generates its bindings with bindgen).
# Usage: bash scripts/install-mpi.sh   (as root, or with sudo available)
# Then: cargo build --release --features mpi; mpirun -np 2 target/release/sheetflow bench ranks
set -euo pipefail
packages="libopenmpi-dev openmpi-bin libclang-dev"
if ! command -v apt-get > /dev/null; then
  echo "install-mpi: no apt-get here; install OpenMPI (headers and mpirun) and libclang by hand" >&2
  exit 1
fi
run_as_root() {
  if [ "$(id -u)" -eq 0 ]; then "$@"; elif command -v sudo > /dev/null; then sudo "$@"; else
    echo "install-mpi: need root (or sudo) to install $packages" >&2; exit 1; fi
}
if dpkg -s $packages > /dev/null 2>&1; then
  echo "install-mpi: $packages already installed"
  exit 0
fi
run_as_root apt-get update -qq
run_as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $packages > /dev/null
echo "install-mpi: installed $packages"
