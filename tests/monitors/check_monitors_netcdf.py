#!/usr/bin/python3
"""`staff monitors --out X.nc` read back with netCDF4 (the reader of the products tests), against
the CSV outputs and the JSON summary of the same run (docs/science-monitors.md, "Batch netCDF"):
a `staff sim` stream (NBR, 4 min) with FGM 1.5 % high and a right-hand circular wave at 2 Hz,
theta_kB 30 deg. Checks: every DC estimate of --dc-csv is a record of the dc dimension with the
same time, verdict and ratio (to the bit: the CSV prints 17 digits); the analysed bins of
--waves-csv are the finite ellipticities of the cell x frequency variables, with the same values;
psd_trace has every bin; the noise intervals of --noise-csv are the noise_interval records; the
global attributes hold the JSON's 1 h statistics; the wave's bin is right-handed (sense 1),
ellipticity >= 0.95, theta_kB within 2 deg of 30.

usage: check_monitors_netcdf.py STAFF WORKDIR CONFIG    exit 0 pass, 1 fail, 77 skipped
"""

import csv
import json
import os
import subprocess
import sys

try:
    import numpy as np
    import netCDF4
except ImportError as e:
    print(f"SKIP: {e} (python3-netcdf4 and python3-numpy are needed)")
    sys.exit(77)

SCENARIO = """name: "monitors_netcdf"
spacecraft: 1
rate: NBR
duration_s: 240
start_utc: "2001-02-24T21:00:00Z"
seed: 5
attitude { ra_deg: 35.0 dec_deg: 62.0 packet_interval_s: 60 }
dc_field { level_gse_nt { x: 45 y: -40 z: 20 } }
waves { name: "rh" frequency_hz: 2.0 amplitude_nt: 0.5 polarisation: RIGHT theta_kb_deg: 30 phi_deg: 40 }
fgm { noise_rms_nt { x: 0.01 y: 0.01 z: 0.01 } gain_error { x: 0.015 y: 0.015 z: 0.015 } }
"""

failures = []


def check(ok, what):
    print(f"  {'ok  ' if ok else 'FAIL'} {what}")
    if not ok:
        failures.append(what)


def main():
    staff, work, config = sys.argv[1:4]
    os.makedirs(work, exist_ok=True)
    scen, raw, nc = (os.path.join(work, n) for n in ("s.textproto", "s.dwp", "m.nc"))
    dc_csv, waves_csv, noise_csv = (os.path.join(work, n) for n in ("dc.csv", "waves.csv", "noise.csv"))
    open(scen, "w").write(SCENARIO)
    subprocess.run([staff, "sim", scen, "--out", raw, "--quiet"], check=True, stdout=subprocess.DEVNULL)
    r = subprocess.run([staff, "monitors", raw, "--config", config, "--out", nc, "--dc-csv", dc_csv,
                        "--waves-csv", waves_csv, "--noise-csv", noise_csv],
                       check=True, capture_output=True, text=True)
    summary = json.loads(r.stdout)
    ds = netCDF4.Dataset(nc)
    ds.set_auto_mask(False)

    dc = list(csv.DictReader(open(dc_csv)))
    check(len(dc) == len(ds.dimensions["dc"]) and len(dc) > 200, f"{len(dc)} DC estimates in both")
    verdicts = ds["dc_verdict"].flag_meanings.split()
    check([int(x["tt2000_ns"]) for x in dc] == list(ds["dc_time"][:]), "the same DC times")
    check([x["verdict"] for x in dc] == [verdicts[v] for v in ds["dc_verdict"][:]], "the same verdicts")
    ratio = np.array([float(x["ratio"]) for x in dc])
    check(np.array_equal(ratio, ds["dc_ratio"][:], equal_nan=True), "the same ratios, bit for bit")

    w1h = summary["dc_statistics"]["window_0"]
    check(ds.getncattr("xcal_window_0_ratio_mean") == w1h["ratio_mean"]
          and ds.getncattr("xcal_window_0_count") == w1h["ratio_count"], "global 1 h statistics = JSON")
    check(abs(w1h["ratio_mean"] * 1.015 - 1) < 1e-3, f"1 h ratio {w1h['ratio_mean']:.6f} x 1.015 = 1 within 0.1 %")

    nb = len(ds.dimensions["frequency"])
    check(nb == 129 and ds["psd_trace"].shape == (len(ds.dimensions["cell"]), nb), "psd_trace: every bin of every cell")
    freq = ds["frequency"][:]
    waves = list(csv.DictReader(open(waves_csv)))
    ell, sense, theta = ds["ellipticity"][:], ds["sense"][:], ds["theta_kb"][:]
    start = list(ds["cell_start"][:])
    check(int(np.isfinite(ell).sum()) == len(waves) > 0, f"{len(waves)} analysed bins in both")
    same = True
    for w in waves:
        i = start.index(int(w["start_tt2000_ns"]))
        k = int(round(float(w["frequency_hz"]) / (freq[1] - freq[0])))
        same &= ell[i, k] == abs(float(w["ellipticity"])) and theta[i, k] == float(w["theta_kb_deg"])
        same &= {"right": 1, "left": 2}.get(w["sense"], 0) == sense[i, k]
    check(same, "the analysed bins' ellipticity, sense and theta_kB equal the CSV's")
    k = int(round(2.0 / (freq[1] - freq[0])))
    check(all(sense[i, k] == 1 and ell[i, k] >= 0.95 and abs(theta[i, k] - 30) < 2 for i in range(len(start))),
          f"the 2 Hz wave: right-handed, ellipticity >= 0.95, theta_kB 30 +- 2 in all {len(start)} cells")

    bands = [x for x in csv.DictReader(open(noise_csv)) if x["kind"] == "band"]
    starts = sorted({int(x["start_tt2000_ns"]) for x in bands})
    check(starts == list(ds["noise_start"][:]) and len(starts) == summary["noise_intervals"],
          f"{len(starts)} noise intervals in both")
    first = [x for x in bands if int(x["start_tt2000_ns"]) == starts[0]]
    check(np.array_equal([float(x["ratio_x"]) for x in first], ds["noise_ratio"][0, :len(first), 0]),
          "the first interval's band ratios equal the CSV's")
    print(f"{'FAIL' if failures else 'PASS'}: {len(failures)} failures")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
