#!/usr/bin/env python3
"""The k-epsilon closure's k budget over the bed of an oscillatory column run, at the crest and
the trough of its phase averages.

    python3 scripts/k_budget.py RUN [RUN...]

RUN is a run directory written under `fluid.turbulence = "k_epsilon"` by a program of
2026-12-25 or later (which writes the budget terms): its `phase_averages.nc`, or for a run
without grains (which writes none) its `profiles.nc` averaged here over 12 phase bins of the
forcing period of its `case.toml`, after its first `--skip-periods` periods (2). For each run
the script takes the phase bins of the largest onshore and offshore velocity of the top layer
(crest and trough), finds the bed's top there (the highest layer of solid fraction above
`--top-fraction`, 0.3 by default), and prints, at heights over that top, the layer's solid
fraction, velocity, k, epsilon, nu_t, the length scale l = C_mu^(3/4) k^(3/2) / epsilon and the
budget's terms (m^2/s^3): production P, dissipation epsilon, the grains' drag damping D, the
buoyancy B, the transport T and their sum dk/dt = T + P - epsilon - D + B. A clear-water run
over a fixed bed (no grains) is read the same way, its bed top being its floor.
"""

import argparse
import sys
import tomllib

import numpy as np
import xarray as xr

C_MU = 0.09
HEIGHTS_MM = [0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0]
TERMS = ["k_production", "epsilon", "k_drag_damping", "k_buoyancy", "k_transport"]


def crest_and_trough(data):
    """The phase bins of the top layer's largest onshore and offshore velocity."""
    top = data.u.values[:, -1]
    return int(np.nanargmax(top)), int(np.nanargmin(top))


def bed_top(data, phase_bin, fraction):
    """Height (m) of the top face of the highest layer whose solid fraction exceeds `fraction`;
    the floor (0) for a column without grains."""
    c = data.c.values[phase_bin]
    z = data.z.values
    packed = np.where(c > fraction)[0]
    if packed.size == 0:
        return 0.0
    dz = z[1] - z[0]
    return z[packed.max()] + 0.5 * dz


def rows(data, phase_bin, top):
    """One dict per height of HEIGHTS_MM over the bed's top."""
    z = data.z.values
    out = []
    for height in HEIGHTS_MM:
        n = int(np.searchsorted(z, top + 1e-3 * height))
        if n >= z.size:
            break
        k = data.k.values[phase_bin, n]
        eps = data.epsilon.values[phase_bin, n]
        row = {
            "mm": height,
            "c": data.c.values[phase_bin, n],
            "u": data.u.values[phase_bin, n],
            "k": k,
            "nu_t": data.nu_t.values[phase_bin, n],
            "l_mm": 1e3 * C_MU**0.75 * k**1.5 / eps,
        }
        for term in TERMS:
            row[term] = data[term].values[phase_bin, n]
        row["net"] = (
            row["k_transport"]
            + row["k_production"]
            - row["epsilon"]
            - row["k_drag_damping"]
            + row["k_buoyancy"]
        )
        out.append(row)
    return out


def phase_averages(path, skip_periods, bins=12):
    """The run's phase averages: its own file, or its profiles averaged over `bins` phase bins
    after `skip_periods` periods."""
    try:
        return xr.open_dataset(f"{path}/phase_averages.nc")
    except FileNotFoundError:
        pass
    with open(f"{path}/case.toml", "rb") as case:
        period = tomllib.load(case)["forcing"]["period"]
    profiles = xr.open_dataset(f"{path}/profiles.nc")
    profiles = profiles.sel(time=profiles.time >= skip_periods * period)
    phase_bin = ((profiles.time.values / period) % 1.0 * bins).astype(int)
    profiles = profiles.assign_coords(phase_bin=("time", phase_bin))
    averages = profiles.groupby("phase_bin").mean("time").rename({"phase_bin": "phase"})
    return averages.assign_coords(phase=(averages.phase.values + 0.5) * 360.0 / bins)


def report(path, fraction, skip_periods):
    data = phase_averages(path, skip_periods)
    missing = [term for term in TERMS if term not in data]
    if missing:
        sys.exit(f"{path}: phase_averages.nc has no {', '.join(missing)} (a program before 2026-12-25?)")
    for name, phase_bin in zip(["crest", "trough"], crest_and_trough(data)):
        top = bed_top(data, phase_bin, fraction)
        print(
            f"{path}: {name} (phase {data.phase.values[phase_bin]:.0f} deg), "
            f"bed top {1e3 * top:.2f} mm"
        )
        print(
            "   mm      c      u(m/s)  k(m2/s2)  nu_t(m2/s)  l(mm)     P         eps       D"
            "         B         T         dk/dt"
        )
        for row in rows(data, phase_bin, top):
            print(
                f"  {row['mm']:5.2f} {row['c']:6.3f} {row['u']:8.3f} {row['k']:9.2e} {row['nu_t']:10.2e}"
                f" {row['l_mm']:6.2f} {row['k_production']:9.2e} {row['epsilon']:9.2e}"
                f" {row['k_drag_damping']:9.2e} {row['k_buoyancy']:9.2e} {row['k_transport']:9.2e}"
                f" {row['net']:9.2e}"
            )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+")
    parser.add_argument("--top-fraction", type=float, default=0.3)
    parser.add_argument("--skip-periods", type=float, default=2.0)
    arguments = parser.parse_args()
    for run in arguments.runs:
        report(run, arguments.top_fraction, arguments.skip_periods)


if __name__ == "__main__":
    main()
