#!/usr/bin/python3
"""Whole-command throughput of `staff calibrate` (issue 14): an 1800 s HBR stream (810 000
vector samples, tests/bench/scenarios/hbr_sustained.textproto) calibrated to netCDF (each deflate
level), CDF and CSV, each run timed as a whole process (start-up, FFTW planning or wisdom, the
file write), pinned to one core, warm wisdom unless said; the cold first run (no wisdom file);
and the streaming deconvolver alone (BM_Streaming, Google Benchmark, same core) in the same run
for the ratio; medians of CPU (user + system) and wall time. A timed program, not a test (docs/performance.md, "Batch products").

usage: batch_products.py BUILD_DIR [--runs N] [--cpu C] [--levels 0,1,4] [--work DIR] [--preset caa|themis|staff]
"""

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SRC = os.path.normpath(os.path.join(HERE, "..", ".."))
SAMPLES = 810_000


def timed(cmd, env):
    """(wall s, CPU s (user + system, from the kernel's accounting of the finished process))"""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.monotonic()
    r = subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    dt = time.monotonic() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)}: exit {r.returncode}\n{r.stderr}")
    return dt, (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--cpu", default="0")
    ap.add_argument("--levels", default="0,1,4,9")
    ap.add_argument("--work", default=None)
    ap.add_argument("--preset", default=None, help="staff calibrate --preset (default: the configuration's)")
    a = ap.parse_args()
    staff = os.path.join(a.build, "services", "staff")
    bench = os.path.join(a.build, "tests", "bench", "staff_bench_calibration")
    for program, how in ((staff, "build the project (deploy/dev.sh build)"),
                         (bench, "configure the build with -DSTAFF_BENCH=ON (off by default; "
                                 "deploy/bench.sh does it)")):
        if not os.access(program, os.X_OK):
            raise SystemExit(f"batch_products: {program} not found: {how}")
    work = a.work or tempfile.mkdtemp(prefix="staff-batch-")
    os.makedirs(work, exist_ok=True)
    dwp = os.path.join(work, "hbr1800_sc1.dwp")
    if not os.path.exists(dwp):
        scen = open(os.path.join(HERE, "scenarios", "hbr_sustained.textproto")).read()
        scen = scen.replace("SPACECRAFT", "1").replace("DURATION", "1800").replace("SEED", "101")
        open(os.path.join(work, "hbr1800.textproto"), "w").write(scen)
        subprocess.run([staff, "sim", os.path.join(work, "hbr1800.textproto"), "--out", dwp, "--quiet"], check=True)
    pin = ["taskset", "-c", a.cpu]
    cache = os.path.join(work, "cache")
    env = dict(os.environ, XDG_CACHE_HOME=cache)
    config = os.path.join(SRC, "config", "staffd.textproto")

    def cmd(out, *extra):
        preset = ["--preset", a.preset] if a.preset else []
        return pin + [staff, "calibrate", dwp, "--config", config, *preset, "--frame", "sr2", "--quiet", "--out", out,
                      *extra]

    # Cold: no wisdom file (FFTW measures every plan), then the file exists.
    cold_env = dict(os.environ, XDG_CACHE_HOME=os.path.join(work, "cold-cache"))
    colds = []
    for i in range(min(3, a.runs)):
        subprocess.run(["rm", "-rf", cold_env["XDG_CACHE_HOME"]])
        colds.append(timed(cmd(os.path.join(work, "cold.nc")), cold_env))
    timed(cmd(os.path.join(work, "warmup.nc")), env)  # writes the wisdom file
    r = subprocess.run(pin + [bench, "--benchmark_filter=^BM_Streaming/1/2/1/0/0$", "--benchmark_repetitions=3",
                              "--benchmark_report_aggregates_only=true", "--benchmark_format=json"],
                       capture_output=True, text=True, check=True)
    med = [b for b in json.loads(r.stdout)["benchmarks"] if b.get("aggregate_name") == "median"][0]
    engine = 1.0 / med["ns_per_sample"] if "ns_per_sample" in med else med["items_per_second"]
    rows = []
    for label, out, extra in ([(f"netCDF deflate {lv}", "x.nc", ["--deflate", lv]) for lv in a.levels.split(",")] +
                              [("netCDF deflate 0 + spectra", "x.nc", ["--spectra"]),
                               ("CDF", "x.cdf", []), ("CDF gzip 1", "x.cdf", ["--deflate", "1"]),
                               ("CSV", "x.csv", [])]):
        runs = [timed(cmd(os.path.join(work, out), *extra), env) for _ in range(a.runs)]
        wall = statistics.median(r[0] for r in runs)
        cpu = statistics.median(r[1] for r in runs)
        rows.append((label, cpu, wall, os.path.getsize(os.path.join(work, out))))
    print(f"staff_bench_calibration BM_Streaming/1/2/1/0/0 (CAA HBR, kThroughput), core {a.cpu}: "
          f"{engine / 1e6:.2f} M samples/s")
    print("cold first run (no wisdom file), netCDF deflate 0: " +
          ", ".join(f"{c:.2f} s CPU ({w:.2f} s wall)" for w, c in colds))
    print("| output | CPU s | wall s | M samples/s by CPU | by wall | / engine (CPU) | file MB |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    for label, cpu, wall, size in rows:
        print(f"| {label} | {cpu:.3f} | {wall:.3f} | {SAMPLES / cpu / 1e6:.2f} | {SAMPLES / wall / 1e6:.2f} | "
              f"{SAMPLES / cpu / engine:.2f} | {size / 1e6:.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
