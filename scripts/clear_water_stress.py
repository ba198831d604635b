#!/usr/bin/env python3
"""The bed stress of a tunnel row's free stream over a fixed bed of its grains, beside a run's.

    python3 scripts/clear_water_stress.py make DATA_DIR OUT_DIR ROW[,ROW...]
    python3 scripts/clear_water_stress.py compare DATA_DIR OUT_DIR ROW[,ROW...] [RUNS_DIR]

`make` writes, for each row of Kranenburg et al.'s (2013) Table 1 (read from
DATA_DIR/validation/kranenburg-2013-net-transport/kranenburg2013_table1.csv), two case files of
clear water in OUT_DIR: the row's free stream without its current, u = u1 cos(wt) + u2 cos(2wt)
with u1 = (u_on - u_off) / 2 and u2 = (u_on + u_off) / 2, over the no-slip floor of a column 80 mm
high, under the k-epsilon closure (`ROW_k_epsilon.toml`) and the mixing length
(`ROW_mixing_length.toml`). The floor's log-law condition makes it a rough wall of
k_s = 30 dz / (2 e), so the layers are dz = 2 e k_s / 30 thick for Nikuradse's k_s = 2.5 D50 of
a flat bed of grains: the skin friction that Swart's (1974) theta_max of the table also assumes.
The vertical stresses are implicit (`time.vertical_diffusion`), so each column runs in about
half a minute: `sheetflow run OUT_DIR/NAME.toml --out OUT_DIR/NAME`.

`compare` phase-averages (24 bins) the floor's stress of the fourth period of each clear-water
run and prints the crest and trough Shields numbers tau / ((s - 1) rho g D50) (s = 2.65), beside
the table's theta_max and, where RUNS_DIR/NAME_quick*/series.csv of a tunnel run exists (the
first match by the row's name in lower case), that run's bed Shields number `theta` averaged
over its compared periods (from the second on). Needs numpy.
"""

import csv
import math
import sys
from pathlib import Path

import numpy as np

TABLE = "validation/kranenburg-2013-net-transport/kranenburg2013_table1.csv"
HEIGHT = 0.08
ROUGHNESS_IN_D = 2.5
CLOSURES = ("k_epsilon", "mixing_length")
BINS = 24
RELATIVE_DENSITY = 2.65


def table(data):
    with open(Path(data) / TABLE) as file:
        return {row["condition"]: row for row in csv.DictReader(file)}


def case_text(row, closure):
    period = float(row["T_s"])
    diameter = float(row["d50_mm"]) * 1e-3
    u_on, u_off = float(row["u_on_red_m_s"]), float(row["u_off_red_m_s"])
    layer = ROUGHNESS_IN_D * diameter * 2.0 * math.e / 30.0
    layers = round(HEIGHT / layer)
    return f"""# Clear water under {row['condition']}'s free stream (no current) over a floor of k_s = 2.5 D
[domain]
size = [0.001, 0.001, {layer * layers}]
cells = [1, 1, {layers}]
[boundaries]
x = "periodic"
y = "periodic"
bottom = "no_slip"
top = "free_slip"
[fluid]
initial_velocity = "free_stream"
turbulence = "{closure}"
[forcing]
kind = "stokes2"
u1 = {(u_on - u_off) / 2}
u2 = {(u_on + u_off) / 2}
period = {period}
[time]
end = {4 * period}
vertical_diffusion = "implicit"
[output]
every = {period / 144}
writers = ["series"]
"""


def read_series(path):
    with open(path) as file:
        rows = list(csv.DictReader(file))
    return {key: np.array([float(row[key]) for row in rows]) for key in rows[0]}


def phase_means(time, values, period, start):
    chosen = (time >= start) & np.isfinite(values)
    bins = ((time[chosen] / period) % 1.0 * BINS).astype(int)
    return np.array([values[chosen][bins == b].mean() for b in range(BINS) if np.any(bins == b)])


def crest_and_trough(means):
    return means.max(), -means.min()


def compare(data, out, rows, runs):
    print("row | Swart theta_max | k-epsilon crest / trough | mixing length crest / trough | run crest / trough")
    print("|---|---|---|---|---|")
    for name in rows:
        row = table(data)[name]
        period = float(row["T_s"])
        diameter = float(row["d50_mm"]) * 1e-3
        scale = (RELATIVE_DENSITY - 1.0) * 9.81 * diameter
        cells = [name, f"{float(row['theta_max']):.2f}"]
        for closure in CLOSURES:
            series = read_series(Path(out) / f"{name}_{closure}" / "series.csv")
            density = 1000.0
            means = phase_means(series["time"], series["tau_bottom"] / density, period, 3 * period)
            crest, trough = crest_and_trough(means / scale)
            cells.append(f"{crest:.2f} / {trough:.2f}")
        matches = sorted(Path(runs).glob(f"{name.lower()}_quick*/series.csv")) if runs else []
        if matches:
            series = read_series(matches[0])
            crest, trough = crest_and_trough(phase_means(series["time"], series["theta"], period, period))
            cells.append(f"{crest:.2f} / {trough:.2f} ({matches[0].parent.name})")
        else:
            cells.append("")
        print("| " + " | ".join(cells) + " |")


def main(arguments):
    if len(arguments) < 4 or arguments[0] not in ("make", "compare"):
        sys.exit(__doc__)
    command, data, out, rows = arguments[:4]
    rows = rows.split(",")
    if command == "make":
        Path(out).mkdir(parents=True, exist_ok=True)
        for name in rows:
            row = table(data)[name]
            for closure in CLOSURES:
                (Path(out) / f"{name}_{closure}.toml").write_text(case_text(row, closure))
    else:
        compare(data, out, rows, arguments[4] if len(arguments) > 4 else None)


if __name__ == "__main__":
    main(sys.argv[1:])
