#!/usr/bin/python3
"""Time from starting staffd to /readyz answering 200, cold (no FFTW wisdom file) and warm (the
file the first start wrote), with a configuration's calibration and spacecraft (default the
shipped config/staffd.textproto): its inputs, output and metrics address are replaced by private
ipc endpoints and an ephemeral port. A timed program, not a test (docs/performance.md, "Start-up
and FFTW wisdom").

usage: staffd_startup.py STAFFD [--config CFG] [--runs N] [--cpu LIST]
prints one line per start and the median of the warm ones.
"""

import argparse
import os
import re
import shutil
import signal
import statistics
import subprocess
import tempfile
import time
import urllib.request


def start(staffd, config, cache, work, cpu):
    env = dict(os.environ, XDG_CACHE_HOME=cache)
    cmd = [staffd, "--config", config, "--input", f"ipc://{work}/in", "--output", f"ipc://{work}/out",
           "--metrics", "127.0.0.1:0"]
    if cpu:
        cmd = ["taskset", "-c", cpu] + cmd
    t0 = time.monotonic()
    p = subprocess.Popen(cmd, env=env, stderr=subprocess.PIPE, text=True)
    port = None
    lines = []
    while port is None:
        line = p.stderr.readline()
        if not line:
            raise SystemExit("staffd exited before it printed its metrics port:\n" + "".join(lines))
        lines.append(line)
        m = re.search(r"metrics on port (\d+)", line)
        if m:
            port = int(m.group(1))
    while True:
        try:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/readyz", timeout=1) as r:
                if r.status == 200:
                    break
        except Exception:
            pass
        time.sleep(0.005)
    ready = time.monotonic() - t0
    p.send_signal(signal.SIGTERM)
    rest = p.stderr.read()
    p.wait(timeout=60)
    wisdom = [l for l in (lines + rest.splitlines()) if "fftw_wisdom" in l]
    return ready, wisdom


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("staffd")
    ap.add_argument("--config", default=os.path.join(os.path.dirname(__file__), "..", "..", "config", "staffd.textproto"))
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--cpu", default="")
    a = ap.parse_args()
    work = tempfile.mkdtemp(prefix="staffd-startup-")
    cache = os.path.join(work, "cache")
    try:
        cold, w = start(a.staffd, a.config, cache, work, a.cpu)
        print(f"cold (no wisdom file): ready in {cold:.3f} s; {'; '.join(x.strip()[-120:] for x in w)}")
        warm = []
        for i in range(a.runs):
            t, w = start(a.staffd, a.config, cache, work, a.cpu)
            warm.append(t)
            print(f"warm {i + 1}: ready in {t:.3f} s; {'; '.join(x.strip()[-100:] for x in w)}")
        print(f"median warm start to /readyz 200: {statistics.median(warm):.3f} s "
              f"(min {min(warm):.3f}, max {max(warm):.3f}, {len(warm)} runs); cold {cold:.3f} s")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
