#!/usr/bin/env python3
"""The crest erosion depth and sheet thickness of oscillatory tunnel runs beside the fits of
Dohmen-Janssen et al. (2001) to their measurements.

    python3 scripts/sheet_depth.py [--data DIR] RUN [RUN...]

RUN is a run directory written by `sheetflow validate ROW` for a tunnel row of Kranenburg et
al.'s (2013) Table 1 (B7, B8, C11, MA5010, D12, ...) or an erosion condition of Dohmen-Janssen et
al. (I1, I2, E2); the row is read from the directory's name (`b7_quick.lid_z_match` -> B7) or
given as `ROW=RUN`. From the period notes of the run's `validation.json` (its compared periods)
the script takes the mean crest erosion depth (the still bed at flow reversal minus the still
bed at the crest, grains faster than 1 cm/s moving, as the I1 and E2 checks take it) and the
mean crest sheet thickness (the still bed to the instantaneous c = 0.08 at the crest). The source
measured delta_s to the level of the *time-averaged* c = 0.08 (the I1 and E2 checks take it so),
which lies lower in a sheet that collapses between the crests, so the delta_s ratio is an
indication; the erosion depth is defined as the source's.

Dohmen-Janssen et al. (2001, J. Geophys. Res. 106(C11), 27103-27115, their eqs. 4-7) fit the
measured crest erosion depth as linear in the crest's wave Shields number, and the sheet
thickness by its measured ratio to it (2.9 for 0.21 and 0.32 mm, 4.5 for 0.13 mm):

    d_c = 4.5 theta_w D50,   delta_s = 13 theta_w D50       (D50 0.21 mm and coarser)
    d_c = 7.8 theta_w D50,   delta_s = 35 theta_w D50       (D50 0.13 mm, a thicker sheet)

with theta_w = f_w u_on^2 / (2 (s - 1) g D50), f_w Swart's (1974) friction factor
exp(5.213 (k_s / a)^0.194 - 5.977) at the roughness k_s = D50 and the excursion
a = u_on T / (2 pi), u_on the crest's velocity amplitude (`u_on_red_m_s` of Table 1; for I1, I2
and E2 the wave's amplitude u_a of their Table 2, which gives their theta_w within 2 %), s =
2.65. The script prints, per run, theta_w, the fits' d_c and delta_s, the model's and their
ratios.
"""

import argparse
import csv
import json
import math
import os
import re
import sys

GRAVITY = 9.81
RELATIVE_DENSITY = 2.65
TUNNEL_TABLE = "validation/kranenburg-2013-net-transport/kranenburg2013_table1.csv"
EROSION_TABLE = (
    "validation/dohmen-janssen-2001-erosion-depth/"
    "dohmen-janssen2001_table2_conditions_erosion_depth.csv"
)


def read_rows(path):
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def conditions(data):
    """Each row's (D50 m, period s, crest velocity m/s) by its upper-case name."""
    table = {}
    for row in read_rows(os.path.join(data, TUNNEL_TABLE)):
        table[row["condition"].upper()] = (
            float(row["d50_mm"]) * 1e-3,
            float(row["T_s"]),
            float(row["u_on_red_m_s"]),
        )
    erosion = os.path.join(data, EROSION_TABLE)
    if os.path.exists(erosion):
        for row in read_rows(erosion):
            table.setdefault(
                row["condition"].upper(),
                (
                    float(row["D50_mm"]) * 1e-3,
                    float(row["T_s"]),
                    float(row["u_a_m_s"]),
                ),
            )
    return table


def wave_shields(d50, period, crest_velocity):
    """Swart's friction factor at k_s = D50 and the crest's wave Shields number."""
    excursion = crest_velocity * period / (2.0 * math.pi)
    friction = math.exp(5.213 * (d50 / excursion) ** 0.194 - 5.977)
    return friction * crest_velocity**2 / (2.0 * (RELATIVE_DENSITY - 1.0) * GRAVITY * d50)


def fit_coefficients(d50):
    """Dohmen-Janssen et al.'s (d_c, delta_s) per theta_w D50 for the sand's size."""
    return (7.8, 35.0) if d50 < 0.17e-3 else (4.5, 13.0)


PERIOD_NOTE = re.compile(
    r"^period (\d+): erosion depth ([-\d.]+) mm at the crest, [-\d.]+ mm at the trough; "
    r"delta_s ([-\d.]+) mm at the crest"
)


def model_depths(run):
    """Mean over the compared periods of the crest erosion depth and sheet thickness (m)."""
    with open(os.path.join(run, "validation.json")) as handle:
        notes = json.load(handle)["notes"]
    periods = [match for match in map(PERIOD_NOTE.match, notes) if match]
    if not periods:
        raise SystemExit(f"{run}: validation.json holds no period's levels")
    erosion = [float(match.group(2)) * 1e-3 for match in periods]
    sheet = [float(match.group(3)) * 1e-3 for match in periods]
    return sum(erosion) / len(erosion), sum(sheet) / len(sheet), len(periods)


def row_and_run(argument):
    if "=" in argument:
        name, run = argument.split("=", 1)
        return name.upper(), run
    name = re.split(r"[._]", os.path.basename(os.path.normpath(argument)))[0]
    return name.upper(), argument


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", help="RUN or ROW=RUN")
    parser.add_argument("--data", default="../shared", help="the measured data (../shared)")
    arguments = parser.parse_args()
    table = conditions(arguments.data)
    print(
        "row | D50 mm | theta_w | periods | d_c model / fit mm (ratio) | "
        "delta_s model / fit mm (ratio)"
    )
    for argument in arguments.runs:
        name, run = row_and_run(argument)
        if name not in table:
            sys.exit(f"{run}: no row {name} in the tables")
        d50, period, crest_velocity = table[name]
        theta = wave_shields(d50, period, crest_velocity)
        erosion_per, sheet_per = fit_coefficients(d50)
        erosion_fit, sheet_fit = erosion_per * theta * d50, sheet_per * theta * d50
        erosion, sheet, periods = model_depths(run)
        print(
            f"{name} | {d50 * 1e3:.3f} | {theta:.3f} | {periods} | "
            f"{erosion * 1e3:.2f} / {erosion_fit * 1e3:.2f} ({erosion / erosion_fit:.2f}) | "
            f"{sheet * 1e3:.2f} / {sheet_fit * 1e3:.2f} ({sheet / sheet_fit:.2f})"
        )


if __name__ == "__main__":
    main()
