#!/usr/bin/python3
"""Tests deploy/kubernetes/reprocess-day.sh (the Indexed Job's step) on a real stream: the demo's
sample stream (4 minutes, NBR -> HBR -> NBR, a lost packet) is cut by packet time into one-minute
"days" as an archive would hold them; the script runs once per index; the rows of all indices
together must be exactly the rows of one `staff calibrate` over the whole stream (every sample
once, same values: the overlap gives the kernel the same neighbours). With OVERLAP_BYTES=0 the
samples near the cuts must differ, which shows the comparison can fail.

usage: check_reprocess_day.py STAFF MAKE_SAMPLE_STREAM WORKDIR ; exit 0 pass, 1 fail.
"""

import datetime as dt
import os
import shutil
import struct
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
SRC = os.path.normpath(os.path.join(HERE, "..", ".."))
SCRIPT = os.path.join(SRC, "deploy", "kubernetes", "reprocess-day.sh")
PERIOD_S = 60
NAME_FORMAT = "%Y%m%dT%H%M%S"
# Enough for this stream: half a CAA kernel plus one packet at both rates (NBR 100-sample packets,
# HBR 450), at this stream's octet rates (at most ~2.8 kB/s, raw 16-bit HBR): 6 s x 2.8 kB < 24 KiB.
OVERLAP_BYTES = 24576
TAI_MINUS_UTC_2003 = 32
UNIX_MINUS_1958 = 378_691_200  # seconds from 1958-01-01 to 1970-01-01


def packets(data):
    """(unix time s, octets) of each packet of a raw file (ICD 1-3)."""
    pos = 0
    while pos + 12 <= len(data):
        length = struct.unpack(">H", data[pos + 4:pos + 6])[0] + 7
        coarse, fine = struct.unpack(">IH", data[pos + 6:pos + 12])
        yield coarse - UNIX_MINUS_1958 - TAI_MINUS_UTC_2003 + fine / 65536.0, data[pos:pos + length]
        pos += length


def rows(path):
    with open(path) as f:
        lines = f.read().splitlines()
    assert lines and lines[0].startswith("tt2000_ns"), f"{path}: no CSV header"
    return lines[1:]


def run_days(staff, archive, out, indices, start_date, overlap):
    shutil.rmtree(out, ignore_errors=True)
    os.makedirs(out)
    env = dict(os.environ, START_DATE=start_date, SPACECRAFT="1", FRAME="sr2", STAFF=staff,
               CONFIG=os.path.join(SRC, "config", "staffd.textproto"), ARCHIVE_DIR=archive, OUT_DIR=out,
               NAME_FORMAT=NAME_FORMAT, PERIOD_S=str(PERIOD_S), OVERLAP_BYTES=str(overlap))
    got = []
    for i in indices:
        r = subprocess.run(["bash", SCRIPT, str(i)], env=env, capture_output=True, text=True, timeout=300)
        if r.returncode != 0:
            raise SystemExit(f"FAIL reprocess-day.sh index {i} exit {r.returncode}:\n{r.stdout}{r.stderr}")
        print("   ", r.stdout.strip().splitlines()[-1])
    for name in sorted(os.listdir(out)):
        got += rows(os.path.join(out, name))
    return got


def main():
    staff, make_stream, work = sys.argv[1:4]
    shutil.rmtree(work, ignore_errors=True)
    archive = os.path.join(work, "raw")
    os.makedirs(archive)
    whole = os.path.join(work, "whole.dwp")
    subprocess.run([make_stream, whole], check=True, capture_output=True)
    data = open(whole, "rb").read()

    # Cut into one-minute files by packet time.
    files = {}
    for t, octets in packets(data):
        start = int(t // PERIOD_S) * PERIOD_S
        files.setdefault(start, bytearray()).extend(octets)
    assert sum(len(v) for v in files.values()) == len(data), "the cut lost octets"
    for start, octets in files.items():
        name = dt.datetime.fromtimestamp(start, dt.timezone.utc).strftime(NAME_FORMAT)
        open(os.path.join(archive, name + ".dwp"), "wb").write(octets)
    starts = sorted(files)
    day0 = dt.datetime.fromtimestamp(starts[0], dt.timezone.utc)
    start_date = day0.strftime("%Y-%m-%d")
    origin = int(dt.datetime(day0.year, day0.month, day0.day, tzinfo=dt.timezone.utc).timestamp())
    indices = [(s - origin) // PERIOD_S for s in starts]
    sizes = {dt.datetime.fromtimestamp(s, dt.timezone.utc).strftime("%H:%M"): len(files[s]) for s in starts}
    print(f"archive: {len(files)} files of {PERIOD_S} s, octets {sizes}; indices {indices} from {start_date}")

    ref_csv = os.path.join(work, "whole.csv")
    subprocess.run([staff, "calibrate", whole, "--config", os.path.join(SRC, "config", "staffd.textproto"),
                    "--sc", "1", "--frame", "sr2", "--quiet", "--out", ref_csv], check=True, capture_output=True)
    ref = rows(ref_csv)

    # Same times and flags exactly; values to 1e-12 of the largest |B|: the FFT blocks of the
    # streaming deconvolver fall differently in a shorter input, so the last bits of a sum differ
    # (measured: 1.1e-12 nT of 710 nT), while a missing neighbour changes a sample by far more.
    scale = max(abs(float(v)) for r in ref for v in r.split(",")[1:4])
    tol = 1e-12 * scale

    def compare(got):
        """(rows beyond tolerance or with other times/flags, largest value difference)"""
        bad, worst = abs(len(got) - len(ref)), 0.0
        for a, b in zip(got, ref):
            fa, fb = a.split(","), b.split(",")
            d = max(abs(float(x) - float(y)) for x, y in zip(fa[1:4], fb[1:4]))
            worst = max(worst, d)
            bad += fa[0] != fb[0] or fa[4] != fb[4] or d > tol
        return bad, worst

    failed = 0
    print(f"reprocess with OVERLAP_BYTES={OVERLAP_BYTES}:")
    got = run_days(staff, archive, os.path.join(work, "out"), indices, start_date, OVERLAP_BYTES)
    times = [int(r.split(",", 1)[0]) for r in got]
    once = len(times) == len(set(times)) == len(ref) and times == sorted(times)
    print(f"  {'ok  ' if once else 'FAIL'} every sample once, in order: {len(times)} rows, {len(set(times))} "
          f"distinct times, {len(ref)} in the whole-stream run")
    bad, worst = compare(got)
    print(f"  {'ok  ' if bad == 0 else 'FAIL'} same times, flags and values (to {tol:.2e} nT) as one staff "
          f"calibrate over the whole stream: {bad} rows differ, largest difference {worst:.2e} nT")
    failed += (not once) + (bad != 0)

    print("reprocess with OVERLAP_BYTES=0 (no overlap):")
    bare = run_days(staff, archive, os.path.join(work, "out0"), indices, start_date, 0)
    bad0, worst0 = compare(bare)
    print(f"  {'ok  ' if bad0 > 0 else 'FAIL'} without the overlap {bad0} rows differ (largest {worst0:.2e} nT): "
          "the comparison above can fail")
    failed += bad0 == 0
    print(f"{3 - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
