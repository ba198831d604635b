#!/usr/bin/env python3
"""The grains' contact stress through the bed of an oscillatory column run at the crest and the
trough of its phase averages: where the bed yields.

    python3 scripts/granular_stress.py RUN [RUN...]

RUN is a run directory with grains written by a program of 2026-12-25 or later (its
`phase_averages.nc` holds `contact_shear_stress` and `contact_normal_stress`, the method of
planes of docs/theory.md §4). For each run the script takes the phase bins of the largest
onshore and offshore velocity of the top layer (crest and trough) and finds the still bed there
as the validation's checks do: going up from the densest layer, the first layer whose grains
move faster than `--moving` (1 cm/s) or whose solid fraction falls below half the densest.
It prints, at heights over that level in grain diameters (`--diameter`, else the case's
`particles.diameter`), the layer's solid fraction c, grain velocity u_s, the contact stresses
tau_c and sigma_c (Pa), the buoyant weight of the grains above, W' = (rho_s - rho) g
integral_z^top c dz (Pa), and the mobilised friction mu = tau_c / sigma_c; then one line per
bin with the still bed's height, tau_c, sigma_c, W' and mu there, and the largest |mu| in the
bed below it. In a bed that yields by Coulomb's rule the still bed lies where mu meets the
packing's friction: d/D = theta / (mu c) for the depth d of a bed of packing c under a bed
Shields number theta.
"""

import argparse
import sys
import tomllib

import numpy as np
import xarray as xr

GRAVITY = 9.81
DEPTHS_D = [-16, -12, -8, -6, -4, -2, -1, 0, 1, 2, 4, 6, 8]


def crest_and_trough(data):
    """The phase bins of the top layer's largest onshore and offshore velocity."""
    top = data.u.values[:, -1]
    return int(np.nanargmax(top)), int(np.nanargmin(top))


def still_bed(c, u_s, moving):
    """Index of the still bed's layer: going up from the densest layer, the first that moves
    faster than `moving` (m/s) or holds less than half the densest layer's solid fraction."""
    densest = int(np.nanargmax(c))
    for k in range(densest, len(c)):
        if abs(u_s[k]) > moving or c[k] < 0.5 * c[densest]:
            return k
    return len(c) - 1


def weight_above(z, c, reduced_weight):
    """Buoyant weight of the grains above each layer's centre per unit area (Pa): half the
    layer's own and every layer above it."""
    layer = reduced_weight * c * np.gradient(z)
    above = np.cumsum(layer[::-1])[::-1]
    return above - 0.5 * layer


def friction(shear, normal):
    """tau / sigma where sigma carries a load (NaN where it does not)."""
    return shear / normal if normal > 1e-9 else float("nan")


def report(run, moving, diameter):
    case = tomllib.load(open(f"{run}/case.toml", "rb"))
    particles, fluid = case["particles"], case["fluid"]
    d = diameter if diameter else particles.get("diameter")
    if d is None:
        sys.exit(f"{run}: the case gives no particles.diameter; give --diameter")
    reduced_weight = (particles["density"] - fluid["density"]) * GRAVITY
    data = xr.open_dataset(f"{run}/phase_averages.nc")
    if "contact_shear_stress" not in data:
        sys.exit(f"{run}: phase_averages.nc holds no contact stress (a program before 2026-12-25)")
    z = data.z.values
    crest, trough = crest_and_trough(data)
    print(f"{run}: crest in phase bin {crest} ({data.phase.values[crest]:.0f} deg), "
          f"trough in bin {trough} ({data.phase.values[trough]:.0f} deg); D = {d * 1e3:.3f} mm")
    for name, phase_bin in (("crest", crest), ("trough", trough)):
        c = data.c.values[phase_bin]
        u_s = data.u_s.values[phase_bin]
        shear = data.contact_shear_stress.values[phase_bin]
        normal = data.contact_normal_stress.values[phase_bin]
        weight = weight_above(z, c, reduced_weight)
        k_bed = still_bed(c, u_s, moving)
        print(f"  {name}: (z - z_b)/D, c, u_s (m/s), tau_c (Pa), sigma_c (Pa), W' (Pa), mu")
        layers = sorted({int(np.argmin(np.abs(z - (z[k_bed] + depth * d)))) for depth in DEPTHS_D})
        for k in layers:
            print(f"    {(z[k] - z[k_bed]) / d:6.1f}  {c[k]:.3f}  {u_s[k]:8.4f}  {shear[k]:8.3f}"
                  f"  {normal[k]:8.3f}  {weight[k]:8.3f}  {friction(shear[k], normal[k]):7.3f}")
        below = [abs(friction(shear[k], normal[k])) for k in range(k_bed)]
        below = [value for value in below if np.isfinite(value)]
        largest = max(below) if below else float("nan")
        print(f"  {name} still bed: z_b = {z[k_bed] * 1e3:.3f} mm, tau_c = {shear[k_bed]:.3f} Pa, "
              f"sigma_c = {normal[k_bed]:.3f} Pa, W' = {weight[k_bed]:.3f} Pa, "
              f"mu = {friction(shear[k_bed], normal[k_bed]):.3f}; largest |mu| below: {largest:.3f}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+")
    parser.add_argument("--moving", type=float, default=0.01,
                        help="grain speed (m/s) above which a layer moves (default 0.01)")
    parser.add_argument("--diameter", type=float, default=None,
                        help="grain diameter (m) for the heights (default: the case's)")
    arguments = parser.parse_args()
    for run in arguments.runs:
        report(run, arguments.moving, arguments.diameter)


if __name__ == "__main__":
    main()
