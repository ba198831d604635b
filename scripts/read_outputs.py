#!/usr/bin/env python3
"""Read a sheetflow run directory with pandas and xarray: an example to start scripts from.

    python3 scripts/read_outputs.py runs/steady_sheetflow

Needs pandas, xarray and scipy (xarray reads the NetCDF-3 files through scipy):
    python3 -m pip install pandas xarray scipy

It prints, from series.csv, the run's last time and, with grains, the mean transport rate and
Shields number over the second half of the run; from profiles.nc, the last velocity profile
u(z) and, with grains, the solid fraction c(z); from periods.csv (periodic forcing), the net
transport per period. Columns and variables are read by name, as docs/outputs.md documents them,
never by position.
"""

import sys
from pathlib import Path

import pandas as pd
import xarray as xr


def summarise(run: Path) -> None:
    series = pd.read_csv(run / "series.csv")
    print(f"series.csv: {len(series)} rows, last time {series['time'].iloc[-1]:.6g} s")
    print(f"  mean velocity at the end: {series['u_mean'].iloc[-1]:.6g} m/s")
    if "q_s" in series:
        second_half = series[series["time"] >= 0.5 * series["time"].iloc[-1]]
        print(f"  mean q_s over the second half: {second_half['q_s'].mean():.6g} m^2/s")
        print(f"  mean theta over the second half: {second_half['theta'].mean():.6g}")

    profiles_path = run / "profiles.nc"
    if profiles_path.exists():
        profiles = xr.open_dataset(profiles_path, engine="scipy")
        last = profiles.isel(time=-1)
        print(f"profiles.nc: {profiles.sizes['time']} times x {profiles.sizes['z']} heights")
        print(f"  u(z) at t = {float(last['time']):.6g} s, top cell: {float(last['u'][-1]):.6g} m/s")
        if "u_s" in profiles:
            peak = int(last["c"].argmax(dim="z"))
            print(
                f"  largest solid fraction {float(last['c'][peak]):.4f} "
                f"at z = {float(last['z'][peak]):.6g} m"
            )
        profiles.close()

    periods_path = run / "periods.csv"
    if periods_path.exists():
        periods = pd.read_csv(periods_path)
        for row in periods.itertuples():
            print(f"period {int(row.period)}: net q_s {row.net_q_s:.6g} m^2/s, net Phi {row.net_phi:.4g}")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    summarise(Path(sys.argv[1]))
