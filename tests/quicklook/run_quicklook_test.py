#!/usr/bin/python3
"""End-to-end test of services/quicklook/staff_quicklook.py against a live publisher on loopback.

Starts the publisher command (the fake publisher in this directory by default; the real staffd
later), runs the quicklook with --once, stops the publisher, and checks the PNG: it exists, has a
sane size, the PNG signature and valid chunk CRCs, is not blank (pixel spread over the whole image
and ink inside every panel), carries the expected panel count and per-topic message counts in its
metadata, and, with --truth, that the quicklook found exactly what the scenario contains (gaps,
run and rate changes, NaN samples).

The publisher command and the truth path may use {endpoint}, {port}, {workdir}, {sc}, {python}
and {src}; they are replaced before use. Exit 0 pass, 1 fail, 77 skip (a Python module is missing).

Example against the real daemon (the lead's wiring; any command that publishes on {endpoint}):
  run_quicklook_test.py --workdir /tmp/qlt --seconds 20 \\
      --publisher "build/services/staffd --config {workdir}/staffd.textproto --replay demo.dwp --speed 4"
"""

import argparse
import importlib
import json
import os
import shlex
import signal
import socket
import struct
import subprocess
import sys
import time
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
SRC = os.path.normpath(os.path.join(HERE, "..", ".."))
SKIP = 77
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def free_port():
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def png_chunks(data):
    """[(type, payload)] of a PNG; raises ValueError on a bad signature, length or CRC."""
    if data[:8] != PNG_SIGNATURE:
        raise ValueError("not a PNG: bad signature")
    pos, chunks = 8, []
    while pos < len(data):
        if pos + 12 > len(data):
            raise ValueError(f"truncated chunk header at octet {pos}")
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        ctype = data[pos + 4:pos + 8]
        payload = data[pos + 8:pos + 8 + length]
        (crc,) = struct.unpack(">I", data[pos + 8 + length:pos + 12 + length])
        if len(payload) != length or zlib.crc32(ctype + payload) != crc:
            raise ValueError(f"chunk {ctype!r} at octet {pos}: bad length or CRC")
        chunks.append((ctype.decode("latin-1"), payload))
        pos += 12 + length
        if ctype == b"IEND":
            break
    if not chunks or chunks[0][0] != "IHDR" or chunks[-1][0] != "IEND":
        raise ValueError("PNG without IHDR first or IEND last")
    return chunks


def png_text(chunks):
    """Text chunks (tEXt, zTXt, iTXt) as a dict."""
    out = {}
    for ctype, p in chunks:
        if ctype == "tEXt":
            k, _, v = p.partition(b"\0")
            out[k.decode("latin-1")] = v.decode("latin-1")
        elif ctype == "zTXt":
            k, _, rest = p.partition(b"\0")
            out[k.decode("latin-1")] = zlib.decompress(rest[1:]).decode("latin-1")
        elif ctype == "iTXt":
            k, _, rest = p.partition(b"\0")
            flag, _method = rest[0], rest[1]
            _lang, _, rest = rest[2:].partition(b"\0")
            _tkey, _, text = rest.partition(b"\0")
            out[k.decode("latin-1")] = (zlib.decompress(text) if flag else text).decode("utf-8")
    return out


class Checks:
    def __init__(self):
        self.failed = 0
        self.passed = 0

    def check(self, ok, what):
        print(f"  {'ok  ' if ok else 'FAIL'} {what}")
        if ok:
            self.passed += 1
        else:
            self.failed += 1
        return ok


def stop_group(proc, grace_s=10.0):
    """SIGTERM to the process group, SIGKILL after grace_s; returns the exit status."""
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGTERM)
        except ProcessLookupError:
            pass
        try:
            return proc.wait(grace_s)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
    return proc.wait()


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    p.add_argument("--workdir", required=True)
    p.add_argument("--publisher", help="command that publishes on {endpoint} (shell words, placeholders)")
    p.add_argument("--endpoint", default="tcp://127.0.0.1:{port}")
    p.add_argument("--sc", type=int, default=1)
    p.add_argument("--seconds", type=float, default=12.0, help="quicklook --once duration")
    p.add_argument("--window", type=float, default=120.0, help="quicklook --window")
    p.add_argument("--truth", help="JSON of counts the quicklook must find (written by the publisher)")
    p.add_argument("--expect-panels", type=int, default=7)
    p.add_argument("--allow-empty", action="append", default=[], metavar="PANEL",
                   help="a panel that may have no data (repeatable)")
    p.add_argument("--expect-nothing", action="store_true",
                   help="no publisher: the quicklook must exit 2 with its 'nothing received' message")
    p.add_argument("--python-dir", default=os.environ.get("STAFF_PYTHON_DIR", os.path.join(SRC, "build", "python")))
    a = p.parse_args()

    for mod, pkg in (("zmq", "python3-zmq"), ("google.protobuf", "python3-protobuf"), ("numpy", "python3-numpy"),
                     ("matplotlib", "python3-matplotlib"), ("PIL", "python3-pil")):
        try:
            importlib.import_module(mod)
        except ImportError:
            print(f"SKIP: Python module {mod} is missing (Debian package {pkg}); quicklook not tested")
            return SKIP
    import matplotlib.image
    import numpy as np

    os.makedirs(a.workdir, exist_ok=True)
    port = free_port()
    subst = {"port": str(port), "workdir": a.workdir, "sc": str(a.sc), "python": sys.executable, "src": SRC}
    endpoint = a.endpoint.format(**subst)
    subst["endpoint"] = endpoint
    out_png = os.path.join(a.workdir, "quicklook.png")
    for stale in (out_png,) + ((a.truth.format(**subst),) if a.truth else ()):
        if os.path.exists(stale):
            os.unlink(stale)
    ql_cmd = [sys.executable, os.path.join(SRC, "services", "quicklook", "staff_quicklook.py"), "--endpoint",
              endpoint, "--sc", str(a.sc), "--once", str(a.seconds), "--window", str(a.window), "--out", out_png,
              "--python-dir", a.python_dir]
    env = dict(os.environ, STAFF_PYTHON_DIR=a.python_dir, MPLBACKEND="Agg")

    if a.expect_nothing:
        r = subprocess.run(ql_cmd, env=env, capture_output=True, text=True, timeout=a.seconds + 60)
        c = Checks()
        c.check(r.returncode == 2, f"exit status 2 when nothing is published (got {r.returncode})")
        c.check("nothing received for spacecraft" in r.stderr, f"clear message on stderr: {r.stderr.strip()[-300:]!r}")
        c.check(not os.path.exists(out_png), "no PNG written")
        print(f"{c.passed} passed, {c.failed} failed")
        return 1 if c.failed else 0

    if not a.publisher:
        p.error("--publisher is required (or --expect-nothing)")
    pub_cmd = [w.format(**subst) for w in shlex.split(a.publisher)]
    print(f"publisher: {' '.join(pub_cmd)}")
    print(f"quicklook: {' '.join(ql_cmd)}")
    with open(os.path.join(a.workdir, "publisher.out"), "w") as po, \
            open(os.path.join(a.workdir, "publisher.err"), "w") as pe:
        pub = subprocess.Popen(pub_cmd, stdout=po, stderr=pe, env=env, start_new_session=True)
        try:
            t0 = time.monotonic()
            ql = subprocess.run(ql_cmd, env=env, capture_output=True, text=True, timeout=a.seconds + 120)
            ql_wall = time.monotonic() - t0
        finally:
            pub_status = stop_group(pub)
    with open(os.path.join(a.workdir, "quicklook.err"), "w") as f:
        f.write(ql.stderr)
    print(f"quicklook exit {ql.returncode} after {ql_wall:.1f} s; publisher exit {pub_status}")
    print("quicklook stderr (tail):\n" + "\n".join("  " + l for l in ql.stderr.strip().splitlines()[-6:]))
    print("publisher stderr (tail):\n" + "\n".join(
        "  " + l for l in open(os.path.join(a.workdir, "publisher.err")).read().strip().splitlines()[-6:]))

    c = Checks()
    if not c.check(ql.returncode == 0, "quicklook --once exit status 0"):
        print(f"{c.passed} passed, {c.failed} failed")
        return 1
    if not c.check(os.path.isfile(out_png), f"PNG written: {out_png}"):
        print(f"{c.passed} passed, {c.failed} failed")
        return 1
    size = os.path.getsize(out_png)
    c.check(20_000 <= size <= 5_000_000, f"PNG size sane: {size} octets (20 kB .. 5 MB)")
    data = open(out_png, "rb").read()
    try:
        chunks = png_chunks(data)
        c.check(True, f"PNG signature and {len(chunks)} chunk CRCs valid")
    except ValueError as e:
        c.check(False, f"PNG structure: {e}")
        print(f"{c.passed} passed, {c.failed} failed")
        return 1
    width, height = struct.unpack(">II", chunks[0][1][:8])
    text = png_text(chunks)
    c.check(text.get("staff.panels") == str(a.expect_panels),
            f"metadata staff.panels = {text.get('staff.panels')} (expected {a.expect_panels})")
    c.check(text.get("staff.spacecraft") == str(a.sc), f"metadata staff.spacecraft = {text.get('staff.spacecraft')}")
    meta = json.loads(text.get("staff.quicklook", "{}"))
    c.check(meta.get("panels") == len(meta.get("panel_names", [])) == a.expect_panels,
            f"metadata panel list: {meta.get('panel_names')}")
    per_topic = json.loads(text.get("staff.messages_per_topic", "{}"))
    print(f"  messages per topic: {per_topic}")
    for suffix in ("wf.sr2", "dc.sr2", "spectra.sr2"):
        n = per_topic.get(f"staff.sc{a.sc}.{suffix}", 0)
        c.check(n > 0, f"received staff.sc{a.sc}.{suffix}: {n} messages")
    c.check(per_topic.get("staff.status", 0) > 0, f"received staff.status: {per_topic.get('staff.status', 0)}")
    tr = meta.get("time_range_utc") or [None, None]
    c.check(bool(tr[0]) and bool(tr[1]) and tr[0] <= tr[1] and text.get("staff.time_range_utc") == f"{tr[0]}/{tr[1]}",
            f"time range in metadata: {tr[0]} .. {tr[1]}")

    # Pixels: the image must not be blank, and every panel must have ink inside its axes.
    img = matplotlib.image.imread(out_png)[:, :, :3]
    c.check(img.shape[1] == width and img.shape[0] == height, f"image {width}x{height} px")
    gray = img.mean(axis=2)
    c.check(gray.std() > 0.05, f"pixel standard deviation {gray.std():.4f} > 0.05 (not blank)")
    for name in meta.get("panel_names", []):
        x0, y0, x1, y1 = meta["panel_boxes_px"][name]
        inner = img[y0 + 3:y1 - 3, x0 + 3:x1 - 3]
        ink = float((np.abs(inner - 1.0).max(axis=2) > 0.15).mean()) if inner.size else 0.0
        npts = meta["panel_points"].get(name, 0)
        if name in a.allow_empty:
            print(f"  (panel {name}: {npts} points, ink {ink:.4f}; allowed to be empty)")
            continue
        c.check(npts > 0 and ink > 0.005, f"panel {name}: {npts} points drawn, ink fraction {ink:.4f} > 0.005")

    if a.truth:
        truth_path = a.truth.format(**subst)
        if c.check(os.path.isfile(truth_path), f"truth written by the publisher: {truth_path}"):
            truth = json.load(open(truth_path))
            for key, want in sorted(truth.items()):
                got = meta.get("samples") if key == "samples_sent" else meta.get(key)
                c.check(got == want, f"{key}: quicklook found {got}, scenario has {want}")
    print(f"{c.passed} passed, {c.failed} failed")
    return 1 if c.failed else 0


if __name__ == "__main__":
    sys.exit(main())
