#!/usr/bin/python3
"""End-to-end test of `staff calibrate` products (issue 14): a simulated HBR stream across the
2016-12-31 leap second calibrated to CSV (--time both), netCDF-4 and CDF (uncompressed and
compressed, with the spectrogram). Checks:
  - the netCDF and CDF files hold exactly the samples of the CSV: times, flags and the bits of
    every double of b (CDF read by the project's reader and, when Java is there, by jcdf);
  - compression changes nothing but the size;
  - both files pass the ISTP attribute check (istp_check.py);
  - the netCDF `time` is UTC: equal to the CSV's ISO time of every sample outside the leap second,
    23:59:59.999999999 inside it;
  - CDF and netCDF hold the same DC field and spectra.

usage: check_products.py STAFF WORKDIR [JAVA JCDF_JAR CLASSES_DIR]   exit 0 pass, 1 fail
"""

import math
import os
import shutil
import struct
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SRC = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(SRC, "services", "products"))
sys.path.insert(0, HERE)
import istp_check  # noqa: E402
import staff_cdf  # noqa: E402
import netCDF4  # noqa: E402

CONFIG = os.path.join(SRC, "config", "staffd.textproto")
failures = []


def check(ok, what):
    print(f"  {'ok  ' if ok else 'FAIL'} {what}")
    if not ok:
        failures.append(what)


def bits(a):
    return np.asarray(a, dtype=np.float64).view(np.uint64)


def read_csv(path):
    times, tt, b, q = [], [], [], []
    with open(path) as f:
        header = f.readline().strip()
        assert header == "time_utc,tt2000_ns,bx_nt,by_nt,bz_nt,quality", header
        for line in f:
            p = line.rstrip("\n").split(",")
            times.append(p[0])
            tt.append(int(p[1]))
            b.append([float(x) for x in p[2:5]])
            q.append(int(p[5]))
    return times, np.array(tt, dtype=np.int64), np.array(b, dtype=np.float64).reshape(-1, 3), np.array(q)


def main():
    staff, work = sys.argv[1], sys.argv[2]
    java = sys.argv[3:6] if len(sys.argv) >= 6 else None
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    env = dict(os.environ, XDG_CACHE_HOME=os.path.join(work, "cache"))
    dwp = os.path.join(work, "leap.dwp")
    subprocess.run([staff, "sim", os.path.join(SRC, "config", "scenarios", "leap_second_2016.textproto"), "--out", dwp, "--quiet"], check=True,
                   env=env)

    def calibrate(out, *extra):
        r = subprocess.run([staff, "calibrate", dwp, "--config", CONFIG, "--frame", "sr2", "--quiet", "--out", out,
                            *extra], env=env, capture_output=True, text=True)
        if r.returncode != 0:
            raise SystemExit(f"FAIL staff calibrate {out}: exit {r.returncode}\n{r.stderr}")
        return r.stderr

    csv = os.path.join(work, "leap.csv")
    calibrate(csv, "--time", "both")
    files = {}
    for name, extra in (("leap.nc", ["--spectra"]), ("leap_deflate.nc", ["--spectra", "--deflate", "4"]),
                        ("leap.cdf", ["--spectra"]), ("leap_gzip.cdf", ["--spectra", "--deflate", "4"])):
        files[name] = os.path.join(work, name)
        calibrate(files[name], *extra)
    iso, tt, b, q = read_csv(csv)
    print(f"CSV: {len(tt)} samples, {iso[0]} .. {iso[-1]}")
    check(len(tt) == 40 * 450, f"{len(tt)} samples, 40 s at 450 Hz")

    ref = None
    for name in ("leap.nc", "leap_deflate.nc"):
        ds = netCDF4.Dataset(files[name])
        ds.set_auto_mask(False)
        got_tt = ds["time_tt2000"][:]
        got_b = ds["b"][:]
        got_q = ds["quality"][:]
        check(np.array_equal(got_tt, tt) and np.array_equal(got_q, q), f"{name}: times and flags equal the CSV's")
        check(np.array_equal(bits(got_b), bits(b)), f"{name}: every double of b equals the CSV's bit for bit")
        if ref is None:
            ref = {v: ds[v][:] for v in ds.variables}
        else:
            same = all(np.array_equal(bits(ref[v]) if ref[v].dtype.kind == "f" else ref[v],
                                      bits(ds[v][:]) if ref[v].dtype.kind == "f" else ds[v][:]) for v in ref)
            check(same, f"{name}: every variable equal to the uncompressed file's")
        ds.close()
    print(f"  sizes: " + ", ".join(f"{n} {os.path.getsize(p) / 1e6:.2f} MB" for n, p in files.items()))

    for name in ("leap.cdf", "leap_gzip.cdf"):
        cdf = staff_cdf.read(files[name])
        check(np.array_equal(cdf["time_tt2000"].values, tt) and np.array_equal(cdf["quality"].values, q),
              f"{name}: times and flags equal the CSV's (project reader)")
        check(np.array_equal(bits(cdf["b"].values), bits(b)), f"{name}: b equals the CSV's bit for bit (project reader)")
        same = all(np.array_equal(bits(ref[v]) if ref[v].dtype.kind == "f" else ref[v],
                                  bits(cdf[v].values) if ref[v].dtype.kind == "f" else cdf[v].values)
                   for v in ref if v != "b_label")
        check(same, f"{name}: every variable equal to the netCDF file's (DC field, spectra, times, segments)")

    # jcdf (independent reader): time_tt2000, quality and b of the CDF files.
    if java:
        java_bin, jar, classes = java
        for name in ("leap.cdf", "leap_gzip.cdf"):
            r = subprocess.run([java_bin, "-cp", f"{jar}:{classes}", "CdfReadBack", files[name]], capture_output=True,
                               text=True)
            if r.returncode != 0:
                check(False, f"{name}: jcdf reads it ({r.stderr.strip()[:300]})")
                continue
            recs, var = {}, None
            for line in r.stdout.splitlines():
                if line.startswith("variable "):
                    var = line.split()[1].rstrip(":")
                    recs[var] = []
                elif line.startswith("  record "):
                    recs[var].append(line.split(": ", 1)[1])
            jb = np.array([[int(x, 16) for x in rec.split()] for rec in recs["b"]], dtype=np.uint64)
            jt = np.array([int(x) for x in recs["time_tt2000"]], dtype=np.int64)
            jq = np.array([int(x) for x in recs["quality"]])
            check(np.array_equal(jb, bits(b)) and np.array_equal(jt, tt) and np.array_equal(jq, q),
                  f"{name}: jcdf reads b, time_tt2000 and quality equal to the CSV's bit for bit")
    else:
        print("  (jcdf not available: the CDF files were read by the project's reader only)")

    for name, loader in (("leap.nc", istp_check.from_netcdf), ("leap.cdf", istp_check.from_cdf)):
        problems = istp_check.check(*loader(files[name]))
        check(not problems, f"{name}: ISTP attribute check" + ("" if not problems else ": " + "; ".join(problems[:8])))

    # UTC: the netCDF `time` against the CSV's ISO text (ERFA) of every sample.
    utc = ref["time"].astype("datetime64[ns]")
    leap = [i for i, t in enumerate(iso) if t.startswith("2016-12-31T23:59:60")]
    other = [i for i in range(len(iso)) if i not in set(leap)]
    text = np.array([t.rstrip("Z") for t in iso])
    check(len(leap) == 450, f"{len(leap)} samples inside the leap second 23:59:60")
    check(np.array_equal(utc[other], text[other].astype("datetime64[ns]")),
          "time (UTC, Unix count) equals the ISO time of every sample outside the leap second")
    check(all(str(u) == "2016-12-31T23:59:59.999999999" for u in utc[leap]), "inside it: 23:59:59.999999999")
    check(bool(np.all(np.diff(ref["time"]) >= 0)), "time never decreases")
    check(np.array_equal(staff_cdf.tt2000_to_datetime64(tt), utc), "staff_cdf.tt2000_to_datetime64 gives the same UTC")
    n_dc, n_sp = len(ref["dc_time"]), len(ref["spectrum_time"])
    check(n_dc >= 35 and n_sp >= 8, f"{n_dc} DC values (1 s cadence) and {n_sp} spectra (4 s)")
    print(f"{len(failures) == 0 and 'PASS' or 'FAIL'}: {len(failures)} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
