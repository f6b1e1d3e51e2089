#!/usr/bin/python3
"""Same-run A/B of the whole `staff calibrate` command (docs/performance.md, "Batch products"): two
builds alternated per invocation (A B, B A, ...), pinned to one core, on the 1800 s HBR file that
tests/bench/batch_products.py makes in WORK; medians of CPU (user + system, from wait4), system
time, minor page faults and wall time, and the median of the per-round B/A ratios. A timed
program, not a test.

usage: calibrate_ab.py BUILD_A BUILD_B [--rounds N] [--preset P] [--ext nc|cdf|csv] [--cpu C]
                       [--work DIR] [-- extra calibrate options]
"""

import argparse
import os
import statistics
import subprocess
import sys
import time

SAMPLES = 810_000


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--preset", default="staff")
    ap.add_argument("--ext", default="nc")
    ap.add_argument("--cpu", default="0")
    ap.add_argument("--work", default="/tmp/staff-batch")
    ap.add_argument("extra", nargs="*")
    o = ap.parse_args()
    dwp = os.path.join(o.work, "hbr1800_sc1.dwp")
    if not os.path.exists(dwp):
        raise SystemExit(f"calibrate_ab: {dwp} not found: run tests/bench/batch_products.py BUILD --work {o.work}")
    env = dict(os.environ, XDG_CACHE_HOME=os.path.join(o.work, "cache"))

    def run(build, tag):
        # Each build with the configuration of its own source tree (build/.. /config).
        cfg = os.path.join(os.path.dirname(os.path.abspath(build)), "config", "staffd.textproto")
        cmd = ["taskset", "-c", o.cpu, os.path.join(build, "services", "staff"), "calibrate", dwp,
               "--config", cfg, "--preset", o.preset, "--frame", "sr2", "--quiet",
               "--out", os.path.join(o.work, f"ab_{tag}.{o.ext}")] + o.extra
        t0 = time.monotonic()
        p = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        _, status, ru = os.wait4(p.pid, 0)
        wall = time.monotonic() - t0
        if status != 0:
            raise SystemExit(f"{' '.join(cmd)}: exit status {status}\n{p.stderr.read().decode()}")
        return ru.ru_utime + ru.ru_stime, ru.ru_stime, ru.ru_minflt, wall

    res = {"A": [], "B": []}
    run(o.a, "A")  # warm-up: the kernel cache and the page cache
    run(o.b, "B")
    for i in range(o.rounds):
        for tag, build in (("A", o.a), ("B", o.b)) if i % 2 == 0 else (("B", o.b), ("A", o.a)):
            res[tag].append(run(build, tag))
    for tag in "AB":
        r = res[tag]
        cpu = statistics.median(x[0] for x in r)
        print(f"{tag}: CPU median {cpu:.3f} s (min {min(x[0] for x in r):.3f}, max {max(x[0] for x in r):.3f}), "
              f"system {statistics.median(x[1] for x in r):.3f} s, page faults {statistics.median(x[2] for x in r):.0f}, "
              f"wall {statistics.median(x[3] for x in r):.3f} s, {SAMPLES / cpu / 1e6:.2f} M samples/s by CPU")
    a = statistics.median(x[0] for x in res["A"])
    b = statistics.median(x[0] for x in res["B"])
    ratios = [y[0] / x[0] for x, y in zip(res["A"], res["B"])]
    print(f"B/A: medians {b / a:.3f}, per-round ratios median {statistics.median(ratios):.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
