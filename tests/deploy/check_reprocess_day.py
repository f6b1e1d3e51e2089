#!/usr/bin/python3
"""Tests deploy/kubernetes/reprocess-day.sh (the Indexed Job's step) on real streams: two
spacecraft's packets in one archive (SC1: the demo's sample stream, 4 minutes, NBR -> HBR -> NBR
with a lost packet; SC2: a simulated HBR stream of the same 4 minutes), cut by packet time into
three 80 s "days" as an archive would hold them. The script runs once per day and spacecraft and
writes netCDF-4 with the spectrogram. Proven:
  - every sample exactly once across the day files, in order;
  - the day files hold what one `staff calibrate` over the whole span holds: the same times, flags
    and segment boundaries, values within 1e-12 of the largest |B| (interior and near the day
    boundaries), the same DC values and spectra;
  - a rerun rewrites identical files (idempotent);
  - without the overlap the samples near the cuts differ (the comparison can fail);
  - CSV output (FORMAT=csv) gives the rows of the whole-span CSV.

usage: check_reprocess_day.py STAFF MAKE_SAMPLE_STREAM WORKDIR ; exit 0 pass, 1 fail.
"""

import datetime as dt
import hashlib
import os
import shutil
import struct
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SRC = os.path.normpath(os.path.join(HERE, "..", ".."))
SCRIPT = os.path.join(SRC, "deploy", "kubernetes", "reprocess-day.sh")
CONFIG = os.path.join(SRC, "config", "staffd.textproto")
PERIOD_S = 80  # a whole number of 4 s spectra intervals
NAME_FORMAT = "%Y%m%dT%H%M%S"
# Half a CAA kernel plus one packet at both rates of SC1 (NBR: (512 + 1 + 100) / 25 = 24.5 s) at
# the archive's octet rate with both spacecraft (SC2's HBR ~2.4 kB/s + SC1 ~2.8 kB/s at most):
# 24.5 s x 5.2 kB/s = 127 kB < 192 KiB.
OVERLAP_BYTES = 196608
TAI_MINUS_UTC_2003 = 32
UNIX_MINUS_1958 = 378_691_200  # seconds from 1958-01-01 to 1970-01-01
SOURCE_DATE_EPOCH = "1044100800"  # fixed creation time: reruns comparable byte for byte

failed = 0


def report(ok, what):
    global failed
    print(f"  {'ok  ' if ok else 'FAIL'} {what}")
    failed += not ok


def packets(data):
    """(unix time s, octets) of each packet of a raw file (ICD 1-3)."""
    pos = 0
    while pos + 12 <= len(data):
        length = struct.unpack(">H", data[pos + 4:pos + 6])[0] + 7
        coarse, fine = struct.unpack(">IH", data[pos + 6:pos + 12])
        yield coarse - UNIX_MINUS_1958 - TAI_MINUS_UTC_2003 + fine / 65536.0, data[pos:pos + length]
        pos += length


def env_for(staff, archive, out, start_date, overlap, sc, fmt):
    return dict(os.environ, START_DATE=start_date, SPACECRAFT=str(sc), FRAME="sr2", FORMAT=fmt, SPECTRA="1",
                STAFF=staff, CONFIG=CONFIG, ARCHIVE_DIR=archive, OUT_DIR=out, NAME_FORMAT=NAME_FORMAT,
                PERIOD_S=str(PERIOD_S), OVERLAP_BYTES=str(overlap), SOURCE_DATE_EPOCH=SOURCE_DATE_EPOCH,
                XDG_CACHE_HOME=os.path.join(os.path.dirname(out), "cache"))


def run_days(staff, archive, out, indices, start_date, overlap, sc, fmt="nc"):
    os.makedirs(out, exist_ok=True)
    env = env_for(staff, archive, out, start_date, overlap, sc, fmt)
    names = []
    for i in indices:
        r = subprocess.run(["bash", SCRIPT, str(i)], env=env, capture_output=True, text=True, timeout=300)
        if r.returncode != 0:
            raise SystemExit(f"FAIL reprocess-day.sh index {i} SC{sc} exit {r.returncode}:\n{r.stdout}{r.stderr}")
        print("   ", r.stdout.strip().splitlines()[-1])
        names.append(r.stdout.strip().split(" to ")[-1])
    return names


def load_nc(path):
    import netCDF4
    ds = netCDF4.Dataset(path)
    ds.set_auto_mask(False)
    v = {name: ds[name][:] for name in ds.variables}
    attrs = {k: ds.getncattr(k) for k in ds.ncattrs()}
    ds.close()
    return v, attrs


def concat(parts, names):
    return {n: np.concatenate([p[n] for p in parts]) for n in names}


def main():
    staff, make_stream, work = sys.argv[1:4]
    shutil.rmtree(work, ignore_errors=True)
    archive = os.path.join(work, "raw")
    os.makedirs(archive)
    sc1 = os.path.join(work, "sc1.dwp")
    subprocess.run([make_stream, sc1], check=True, capture_output=True)
    scenario = open(os.path.join(SRC, "tests", "bench", "scenarios", "hbr_sustained.textproto")).read()
    scenario = (scenario.replace("SPACECRAFT", "2").replace("DURATION", "240").replace("SEED", "7")
                .replace("2001-03-31T06:00:00Z", "2003-02-01T12:00:00Z"))
    open(os.path.join(work, "sc2.textproto"), "w").write(scenario)
    sc2 = os.path.join(work, "sc2.dwp")
    subprocess.run([staff, "sim", os.path.join(work, "sc2.textproto"), "--out", sc2, "--quiet"], check=True)

    # One archive: both spacecraft's packets merged in time order, cut into 80 s files.
    timed = sorted(list(packets(open(sc1, "rb").read())) + list(packets(open(sc2, "rb").read())), key=lambda p: p[0])
    whole = os.path.join(work, "whole.dwp")
    with open(whole, "wb") as f:
        for _, octets in timed:
            f.write(octets)
    files = {}
    for t, octets in timed:
        files.setdefault(int(t // PERIOD_S) * PERIOD_S, bytearray()).extend(octets)
    for start, octets in files.items():
        name = dt.datetime.fromtimestamp(start, dt.timezone.utc).strftime(NAME_FORMAT)
        open(os.path.join(archive, name + ".dwp"), "wb").write(octets)
    starts = sorted(files)
    day0 = dt.datetime.fromtimestamp(starts[0], dt.timezone.utc)
    start_date = day0.strftime("%Y-%m-%d")
    origin = int(dt.datetime(day0.year, day0.month, day0.day, tzinfo=dt.timezone.utc).timestamp())
    indices = [(s - origin) // PERIOD_S for s in starts]
    print(f"archive: {len(files)} files of {PERIOD_S} s, octets {[len(files[s]) for s in starts]}; indices {indices}")

    for sc in (1, 2):
        ref_path = os.path.join(work, f"whole_sc{sc}.nc")
        r = subprocess.run([staff, "calibrate", whole, "--config", CONFIG, "--sc", str(sc), "--frame", "sr2", "--spectra",
                            "--quiet", "--out", ref_path], capture_output=True, text=True,
                           env=dict(os.environ, XDG_CACHE_HOME=os.path.join(work, "cache")))
        if r.returncode != 0:
            raise SystemExit(f"FAIL staff calibrate whole SC{sc}: {r.stderr}")
        ref, _ = load_nc(ref_path)
        print(f"SC{sc}: one staff calibrate over the whole span: {len(ref['time_tt2000'])} samples, "
              f"{len(ref['dc_time'])} DC values, {len(ref['spectrum_time'])} spectra")
        out = os.path.join(work, f"out_sc{sc}")
        names = run_days(staff, archive, out, indices, start_date, OVERLAP_BYTES, sc)
        parts = [load_nc(n)[0] for n in names]
        got = concat(parts, ref.keys() - {"b_label"})
        t = got["time_tt2000"]
        report(len(t) == len(set(t.tolist())) == len(ref["time_tt2000"]) and bool(np.all(np.diff(t) > 0)),
               f"SC{sc}: every sample once, in order: {len(t)} samples in {len(parts)} day files, "
               f"{len(ref['time_tt2000'])} in the whole-span run")
        same_axes = all(np.array_equal(got[v], ref[v]) for v in ("time_tt2000", "time", "quality", "dc_time_tt2000",
                                                                 "dc_quality", "spectrum_time_tt2000",
                                                                 "spectrum_end_tt2000", "spectrum_segments"))
        report(same_axes, f"SC{sc}: the same sample, DC and spectrum times and flags as the whole-span run")
        seg_changes = lambda s: np.flatnonzero(np.diff(s.astype(np.int64)) != 0)
        day_starts = np.cumsum([0] + [len(p["time_tt2000"]) for p in parts[:-1]])
        # Segment numbers count from each file's input: compare where segments change, not numbers
        # (a day boundary is no segment change).
        got_changes = np.concatenate([seg_changes(p["segment"]) + o for p, o in zip(parts, day_starts)])
        report(np.array_equal(got_changes, seg_changes(ref["segment"])),
               f"SC{sc}: segment boundaries at the same samples ({len(got_changes)})")
        scale = float(np.nanmax(np.abs(ref["b"])))
        tol = 1e-12 * scale
        diff = np.abs(got["b"] - ref["b"])
        nan_same = np.array_equal(np.isnan(got["b"]), np.isnan(ref["b"]))
        worst = float(np.nanmax(diff))
        boundary = np.zeros(len(t), dtype=bool)
        for o in day_starts[1:]:
            boundary[max(0, o - 4096):o + 4096] = True
        worst_b = float(np.nanmax(diff[boundary])) if boundary.any() else 0.0
        report(nan_same and worst <= tol,
               f"SC{sc}: b within {tol:.1e} nT of the whole-span run: largest difference {worst:.1e} nT, "
               f"{worst_b:.1e} nT within 4096 samples of a day boundary")
        dc_worst = max(float(np.nanmax(np.abs(got[v] - ref[v]))) for v in ("dc_bx_sr2", "dc_by_sr2", "b_perp"))
        psd_scale = float(np.nanmax(ref["psd"]))
        psd_worst = float(np.nanmax(np.abs(got["psd"] - ref["psd"]))) if len(ref["psd"]) else 0.0
        report(dc_worst <= tol and psd_worst <= 1e-9 * psd_scale,
               f"SC{sc}: DC field within {dc_worst:.1e} nT, spectra within {psd_worst / psd_scale:.1e} of the largest")

        # Idempotent: a rerun rewrites the same files.
        before = {n: hashlib.sha256(open(n, "rb").read()).hexdigest() for n in names}
        run_days(staff, archive, out, indices, start_date, OVERLAP_BYTES, sc)
        after = {n: hashlib.sha256(open(n, "rb").read()).hexdigest() for n in names}
        report(before == after and len(os.listdir(out)) == len(names),
               f"SC{sc}: a rerun rewrites {len(names)} identical files (SHA-256), nothing else in {os.path.basename(out)}")

        if sc == 1:
            bare = [load_nc(n)[0] for n in run_days(staff, archive, os.path.join(work, "out0"), indices, start_date, 0, 1)]
            b0 = np.concatenate([p["b"] for p in bare])
            t0 = np.concatenate([p["time_tt2000"] for p in bare])
            n0 = len(t0) != len(t) or not np.array_equal(t0, t) or float(np.nanmax(np.abs(b0 - ref["b"]))) > tol
            report(n0, "without the overlap the day files differ from the whole-span run: the comparison can fail")

            csv_out = os.path.join(work, "out_csv")
            csv_names = run_days(staff, archive, csv_out, indices, start_date, OVERLAP_BYTES, 1, fmt="csv")
            rows = []
            for n in csv_names:
                rows += open(n).read().splitlines()[1:]
            ctimes = np.array([int(r.split(",", 1)[0]) for r in rows], dtype=np.int64)
            cb = np.array([[float(x) for x in r.split(",")[1:4]] for r in rows])
            report(np.array_equal(ctimes, ref["time_tt2000"]) and float(np.nanmax(np.abs(cb - ref["b"]))) <= tol,
                   f"FORMAT=csv: {len(rows)} rows, the whole-span samples")
    print(f"{'PASS' if not failed else 'FAIL'}: {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
