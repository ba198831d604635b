#!/usr/bin/env python3
"""The roughness the flow of a steady run sees over its bed: the log law fitted to profiles.nc.

    python3 scripts/bed_roughness.py RUN_DIR T_FROM T_TO

Needs numpy and scipy (scipy reads the NetCDF-3 file). Over T_FROM..T_TO (s) it averages the
velocity u(z) and the solid fraction c(z) of profiles.nc, takes the bed's top where c(z) falls
through 0.3, and the friction velocity u* = sqrt(tau_bed / rho) from the mean of series.csv's
`tau_bed` (the stress at the bed, from the column's momentum balance; docs/outputs.md). For each
height z' above the bed's top it prints u+ = u / u*, the rough-wall log law
u+ = ln(30 z' / k_s) / kappa for Nikuradse's k_s = 2.5 D of a flat bed of grains, and the
roughness k_s = 30 z' exp(-kappa u+) that the run's own u+ implies there. A log layer whose
implied k_s is constant with height is a log law of that roughness; kappa = 0.41.

D and rho are read from the run's case.toml (particles.diameter, fluid.density).
"""

import csv
import math
import sys
import tomllib
from pathlib import Path

import numpy as np
from scipy.io import netcdf_file

KAPPA = 0.41
BED_TOP_FRACTION = 0.3


def main(run: Path, start: float, end: float) -> None:
    case = tomllib.loads((run / "case.toml").read_text())
    diameter = case["particles"]["diameter"]
    density = case["fluid"]["density"]
    with open(run / "series.csv", newline="") as file:
        rows = [row for row in csv.DictReader(file) if start <= float(row["time"]) <= end]
    stress = sum(float(row["tau_bed"]) for row in rows) / len(rows)
    friction_velocity = math.sqrt(stress / density)
    profiles = netcdf_file(run / "profiles.nc", "r", mmap=False)
    time = profiles.variables["time"][:]
    z = profiles.variables["z"][:]
    window = (time >= start) & (time <= end)
    velocity = profiles.variables["u"][:][window].mean(axis=0)
    solid = profiles.variables["c"][:][window].mean(axis=0)
    top_layer = int(np.where(solid > BED_TOP_FRACTION)[0].max())
    fall = (solid[top_layer] - BED_TOP_FRACTION) / (solid[top_layer] - solid[top_layer + 1])
    bed_top = z[top_layer] + fall * (z[top_layer + 1] - z[top_layer])
    print(
        f"{run}: {start}-{end} s, bed top {bed_top * 1e3:.3f} mm, "
        f"u* {friction_velocity:.4f} m/s (tau_bed {stress:.4g} Pa), D {diameter * 1e3:.3g} mm"
    )
    print("z' (mm)  z'/D   u+ run   u+ (k_s = 2.5 D)   implied k_s / D")
    for layer in range(top_layer + 1, len(z)):
        height = z[layer] - bed_top
        u_plus = velocity[layer] / friction_velocity
        nikuradse = math.log(30.0 * height / (2.5 * diameter)) / KAPPA
        implied = 30.0 * height * math.exp(-KAPPA * u_plus) / diameter
        print(
            f"{height * 1e3:7.3f} {height / diameter:6.1f} {u_plus:8.2f} "
            f"{nikuradse:12.2f} {implied:17.1f}"
        )


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    main(Path(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]))
