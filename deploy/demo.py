#!/usr/bin/python3
"""The STAFF-SC demo: a simulated spacecraft stream, through the daemon, to a quicklook PNG.

  1. `staff sim SCENARIO --out stream.dwp --truth truth.csv`   (the field the spacecraft saw)
  2. `staffd` on loopback ports chosen here (live mode, PULL in, XPUB out, metrics)
  3. a subscriber (this script) takes every topic; `staff_quicklook` draws the panels
  4. `staff replay stream.dwp --to staffd --speed X`           (faster than real time)
  5. SIGTERM to staffd: it flushes every pipeline and exits 0; the quicklook writes its last PNG
  6. the summary: packets and samples in and out, index continuity, gaps, and what was recovered
     against the scenario's truth (B_perp of the spin-plane DC field, the SR2 waveform)

Run by `deploy/dev.sh demo` (which builds first) and by the ctest `demo` (tests/deploy). Exit 0
when the chain worked and the recovery is within the limits printed at the end, 1 otherwise.
Needs Debian's python3-zmq, python3-protobuf, python3-numpy (python3-matplotlib for the PNG).
"""
import argparse
import json
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request

import numpy as np
import zmq

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--build", default=os.path.join(ROOT, "build"), help="build directory (default build/)")
    p.add_argument("--out", default=None, help="output directory (default BUILD/demo)")
    p.add_argument("--scenario", default=os.path.join(ROOT, "config/scenarios/wave_6hz_with_7p75hz.textproto"))
    p.add_argument("--speed", default="30", help="replay pace, times real time (default 30)")
    p.add_argument("--preset", default=None,
                   help="calibration preset for staffd (default: config/staffd.textproto's, staff; caa: the "
                        "paper's method, to compare)")
    p.add_argument("--timeout", type=float, default=150.0, help="give up after this many seconds (default 150)")
    p.add_argument("--max-bperp-error", type=float, default=0.002,
                   help="largest accepted median relative B_perp error vs truth (default 0.002)")
    p.add_argument("--max-amplitude-error", type=float, default=0.005,
                   help="largest accepted relative amplitude error of a wave vs truth (default 0.005)")
    p.add_argument("--max-phase-error-deg", type=float, default=0.5,
                   help="largest accepted phase error of a wave vs truth in degrees (default 0.5)")
    return p.parse_args()


def say(msg):
    print(f"\n== {msg}", flush=True)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_http(url, deadline):
    while time.monotonic() < deadline:
        try:
            with urllib.request.urlopen(url, timeout=1) as r:
                if r.status == 200:
                    return True
        except OSError:
            time.sleep(0.1)
    return False


def load_truth(path):
    """Truth CSV of `staff sim`: the columns the summary needs (times as exact int64)."""
    with open(path) as f:
        names = f.readline().strip().split(",")
        rows = [line.split(",") for line in f]
    col = {n: i for i, n in enumerate(names)}
    t = np.array([int(r[col["tt2000_ns"]]) for r in rows], dtype=np.int64)
    b = np.array([[float(r[col[c]]) for c in ("bx_sr2_nodc_nt", "by_sr2_nodc_nt", "bz_sr2_nodc_nt")]
                  for r in rows])
    b_perp = np.array([float(r[col["b_perp_nt"]]) for r in rows])
    return {"t": t, "b": b, "b_perp": b_perp}


def load_scenario(path):
    from google.protobuf import text_format
    from staff.v1 import scenario_pb2
    with open(path) as f:
        return text_format.Parse(f.read(), scenario_pb2.Scenario())


class Collector:
    """Every message of every topic, decoded; checks sequence and sample-index continuity."""

    def __init__(self, ctx, endpoint, pb):
        self.pb = pb
        self.sock = ctx.socket(zmq.SUB)
        self.sock.setsockopt(zmq.SUBSCRIBE, b"")
        self.sock.setsockopt(zmq.RCVHWM, 0)
        self.sock.connect(endpoint)
        self.messages = {}       # topic -> count
        self.last_seq = {}       # topic -> last sequence
        self.seq_gaps = 0
        self.wf = {}             # topic -> list of (first_index, t, b, quality)
        self.dc = []
        self.events = []
        self.status = None

    def poll(self, timeout_ms):
        """Receives what arrives within timeout_ms; returns the number of messages taken."""
        n = 0
        while self.sock.poll(timeout_ms if n == 0 else 0):
            topic, payload = self.sock.recv_multipart()
            topic = topic.decode()
            n += 1
            self.messages[topic] = self.messages.get(topic, 0) + 1
            msg = self.decode(topic, payload)
            seq = msg.header.sequence
            prev = self.last_seq.get(topic)
            if prev is not None and seq != prev + 1 and seq != prev:  # equal: a late-joiner re-send
                self.seq_gaps += 1
            if prev is None or seq != prev:
                self.last_seq[topic] = seq
                self.keep(topic, msg)
        return n

    def decode(self, topic, payload):
        kind = topic.split(".")[-1] if topic == "staff.status" else ".".join(topic.split(".")[2:])
        cls = {"status": self.pb.Status, "wf.sr2": self.pb.WaveformBlock, "wf.gse": self.pb.WaveformBlock,
               "dc.sr2": self.pb.DcField, "spectra.sr2": self.pb.Spectrum, "event": self.pb.Event,
               "xcal": self.pb.CrossCalibration, "waves": self.pb.WavePolarisation,
               "noise": self.pb.NoiseFloor}[kind]
        msg = cls()
        msg.ParseFromString(payload)
        return msg

    def keep(self, topic, msg):
        if topic == "staff.status":
            self.status = msg
        elif ".wf." in topic:
            b = np.column_stack([np.array(msg.bx_nt), np.array(msg.by_nt), np.array(msg.bz_nt)])
            self.wf.setdefault(topic, []).append(
                (msg.header.first_sample_index, np.array(msg.tt2000_ns, dtype=np.int64), b,
                 np.array(msg.quality, dtype=np.uint32)))
        elif topic.endswith(".dc.sr2"):
            self.dc.append(msg)
        elif topic.endswith(".event"):
            self.events.append(msg)


def index_accounting(blocks):
    """(samples, duplicated, holes) of a waveform topic from first_sample_index and block lengths."""
    covered = sorted((first, first + len(t)) for first, t, _, _ in blocks)
    samples = sum(b - a for a, b in covered)
    dup = holes = 0
    for (a0, b0), (a1, b1) in zip(covered, covered[1:]):
        if a1 < b0:
            dup += b0 - a1
        elif a1 > b0:
            holes += 1  # a hole in the index: published samples are missing (gaps are not holes)
    return samples, dup, holes


def main():
    args = parse_args()
    build = os.path.abspath(args.build)
    out = os.path.abspath(args.out or os.path.join(build, "demo"))
    os.makedirs(out, exist_ok=True)
    staff, staffd = os.path.join(build, "services/staff"), os.path.join(build, "services/staffd")
    quicklook = os.path.join(ROOT, "services/quicklook/staff_quicklook.py")
    sys.path.insert(0, os.path.join(build, "python"))
    from staff.v1 import messages_pb2 as pb  # generated by the build (staff_proto_python)

    deadline = time.monotonic() + args.timeout
    stream, truth_csv, png = (os.path.join(out, n) for n in ("stream.dwp", "truth.csv", "quicklook.png"))
    for f in (png,):
        if os.path.exists(f):
            os.remove(f)

    say(f"1. staff sim {os.path.relpath(args.scenario, ROOT)}")
    sim = subprocess.run([staff, "sim", args.scenario, "--out", stream, "--truth", truth_csv, "--quiet"],
                         capture_output=True, text=True, check=True)
    sim_summary = json.loads(sim.stdout.strip().splitlines()[-1] if sim.stdout.strip() else sim.stderr.strip().splitlines()[-1])
    sc = int(sim_summary["spacecraft"])
    print(f"   {sim_summary['scenario']}: spacecraft {sc}, {sim_summary['scenario_seconds']} s of data, "
          f"{sim_summary['samples_sent']} of {sim_summary['samples']} samples sent "
          f"({sim_summary['dropped']['science_lost']} science packets lost in transit), "
          f"{sum(sim_summary['packets'].values())} packets -> {os.path.relpath(stream)}")

    p_in, p_out, p_metrics = free_port(), free_port(), free_port()
    ep_in, ep_out = f"tcp://127.0.0.1:{p_in}", f"tcp://127.0.0.1:{p_out}"
    say(f"2. staffd: input {ep_in}, output {ep_out}, metrics http://127.0.0.1:{p_metrics}/metrics, "
        f"calibration preset {args.preset or 'of config/staffd.textproto (staff)'}")
    daemon_log = open(os.path.join(out, "staffd.log"), "w")
    daemon = subprocess.Popen([staffd, "--config", os.path.join(ROOT, "config/staffd.textproto"),
                               "--input", ep_in, "--output", ep_out, "--metrics", f"127.0.0.1:{p_metrics}"]
                              + (["--preset", args.preset] if args.preset else []),
                              stdout=daemon_log, stderr=subprocess.STDOUT)
    procs = [daemon]
    try:
        if not wait_http(f"http://127.0.0.1:{p_metrics}/readyz", deadline):
            raise RuntimeError(f"staffd not ready (log: {daemon_log.name})")
        ctx = zmq.Context()
        col = Collector(ctx, ep_out, pb)
        while col.status is None and time.monotonic() < deadline:  # status is re-sent to a new subscriber
            col.poll(200)
        if col.status is None:
            raise RuntimeError("no staff.status from staffd")

        say(f"3. staff_quicklook --sc {sc} -> {os.path.relpath(png)} (refreshes every 2 s)")
        ql_log = open(os.path.join(out, "quicklook.log"), "w")
        ql = subprocess.Popen(["/usr/bin/python3", quicklook, "--endpoint", ep_out, "--sc", str(sc),
                               "--out", png, "--refresh", "2", "--window", str(sim_summary["scenario_seconds"] + 10),
                               "--python-dir", os.path.join(build, "python")],
                              stdout=ql_log, stderr=subprocess.STDOUT)
        procs.append(ql)
        t_ql = time.monotonic()
        while time.monotonic() - t_ql < 1.5:  # the quicklook connects and subscribes
            col.poll(100)

        say(f"4. staff replay --speed {args.speed}")
        t0 = time.monotonic()
        replay = subprocess.Popen([staff, "replay", stream, "--to", ep_in, "--speed", args.speed],
                                  stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        procs.append(replay)
        while replay.poll() is None and time.monotonic() < deadline:
            col.poll(100)
        replay_s = time.monotonic() - t0
        if replay.returncode != 0:
            raise RuntimeError(f"staff replay failed: {replay.stdout.read()}")
        sent_packets = sum(sim_summary["packets"].values())
        while time.monotonic() < deadline and (col.status is None or col.status.messages_offered < sent_packets):
            col.poll(100)
        print(f"   {sent_packets} packets in {replay_s:.1f} s "
              f"({sim_summary['scenario_seconds'] / replay_s:.0f}x real time)")
        time.sleep(2.5)  # let the quicklook refresh once with everything live so far
        col.poll(0)

        say("5. SIGTERM staffd (flush, publish, exit)")
        daemon.send_signal(signal.SIGTERM)
        while daemon.poll() is None and time.monotonic() < deadline:
            col.poll(100)
        if daemon.returncode != 0:
            raise RuntimeError(f"staffd exited with {daemon.returncode} (log: {daemon_log.name})")
        t_quiet = time.monotonic()
        while time.monotonic() - t_quiet < 1.0:
            if col.poll(100):
                t_quiet = time.monotonic()
        ql.send_signal(signal.SIGTERM)
        ql.wait(timeout=max(1.0, deadline - time.monotonic()))
        if ql.returncode != 0 or not os.path.exists(png):
            raise RuntimeError(f"staff_quicklook exited with {ql.returncode} (log: {ql_log.name})")
        print(f"   staffd exit 0, quicklook exit 0 after {time.monotonic() - t0:.1f} s")
        ok = summary(args, sc, col, sim_summary, load_truth(truth_csv), png, load_scenario(args.scenario))
        return 0 if ok else 1
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()


def summary(args, sc, col, sim_summary, truth, png, scenario):
    say("summary")
    st = col.status
    scs = {s.spacecraft: s for s in st.spacecraft}
    s = scs.get(sc)
    pre = f"staff.sc{sc}."
    ok = True
    reasons = {k: v for k, v in st.rejected_by_reason.items() if v}
    print(f"packets:   {st.messages_offered} offered, {st.packets_rejected} rejected"
          + (f" {reasons}" if reasons else ""))
    if s is not None:
        print(f"samples:   {s.samples_decoded} decoded (the simulator sent {sim_summary['samples_sent']}), "
              f"{s.segments} segments, {s.missing_samples} missing samples")
    for frame in ("sr2", "gse"):
        blocks = col.wf.get(pre + "wf." + frame, [])
        n, dup, holes = index_accounting(blocks)
        print(f"wf.{frame}:    {n} samples in {len(blocks)} blocks, {dup} duplicated, {holes} index holes")
        ok &= dup == 0 and holes == 0 and n > 0
    gaps = [e for e in col.events if e.kind == pb_kind(col, "GAP")]
    missing = sum(e.missing_samples for e in gaps if e.HasField("missing_samples"))
    expected_missing = sim_summary["samples"] - sim_summary["samples_sent"]
    print(f"gaps:      {len(gaps)} gap events, {missing} missing samples reported "
          f"(the simulator dropped {expected_missing})")
    ok &= missing == expected_missing
    events = {}
    for e in col.events:
        name = col.pb.EventKind.Name(e.kind)
        events[name] = events.get(name, 0) + 1
    print(f"events:    {events}")
    print(f"messages:  " + ", ".join(f"{k} {v}" for k, v in sorted(col.messages.items())))
    print(f"sequence:  {col.seq_gaps} sequence gaps")
    ok &= col.seq_gaps == 0

    # B_perp of the spin-plane DC field against the truth at the same instant.
    dc = [m for m in col.dc if m.header.spacecraft == sc and m.quality == 0]
    if dc:
        t_dc = np.array([m.tt2000_ns for m in dc], dtype=np.int64)
        b_dc = np.array([m.b_perp_nt for m in dc])
        ref = np.interp(t_dc.astype(np.float64), truth["t"].astype(np.float64), truth["b_perp"])
        rel = np.abs(b_dc - ref) / ref
        med = float(np.median(rel))
        print(f"B_perp:    {len(dc)} unflagged DC values, {np.median(b_dc):.3f} nT recovered vs "
              f"{np.median(ref):.3f} nT true: relative error median {med:.2e}, max {rel.max():.2e} "
              f"(limit {args.max_bperp_error:g})")
        ok &= med <= args.max_bperp_error
    else:
        print("B_perp:    no unflagged DC values")
        ok = False

    # Each wave of the scenario in the SR2 waveform (step 4, no DC) against the truth: a least-squares
    # sinusoid at the wave's frequency on the same usable samples (tests/simulation does the same).
    blocks = col.wf.get(pre + "wf.sr2", [])
    if blocks:
        t = np.concatenate([b[1] for b in blocks])
        b = np.concatenate([b[2] for b in blocks])
        q = np.concatenate([b[3] for b in blocks])
        idx = np.clip(np.searchsorted(truth["t"], t), 0, len(truth["t"]) - 1)
        usable = (truth["t"][idx] == t) & ((q & UNUSABLE) == 0) & np.isfinite(b).all(axis=1)
        ts = (t[usable] - t[0]) * 1e-9
        cal, ref = b[usable], truth["b"][idx[usable]]
        names = ["slew_limited", "adc_saturated", "edge", "no_spin_fit", "spin_phase_extrapolated",
                 "attitude_missing", "spin_phase_suspect", "flagged_in_window"] + [""] * 6 + \
                ["no_spin_model", "gse_high_pass_edge", "spin_tone_changing"]
        flagged = {n: int(((q >> i) & 1).sum()) for i, n in enumerate(names) if n and ((q >> i) & 1).any()}
        print(f"SR2 waves: {int(usable.sum())} usable samples; flags set: {flagged or 'none'}")
        for wave in scenario.waves:
            if wave.stop_s or wave.start_s:  # fit only where the wave is on (ramps excluded)
                rel_t = (t[usable] - truth["t"][0]) * 1e-9
                on = (rel_t >= wave.start_s + wave.ramp_s) & (rel_t <= (wave.stop_s or 1e300) - wave.ramp_s)
            else:
                on = np.ones(len(ts), dtype=bool)
            worst_a = worst_p = 0.0
            parts = []
            for k, axis in enumerate("xyz"):
                zc, zt = sinusoid(ts[on], cal[on, k], wave.frequency_hz), sinusoid(ts[on], ref[on, k], wave.frequency_hz)
                da, dp = abs(zc) / abs(zt) - 1.0, np.degrees(np.angle(zc / zt))
                parts.append(f"{axis} {abs(zt):.3f} nT {100 * da:+.3f}% {dp:+.3f} deg")
                if abs(zt) > 0.05 * wave.amplitude_nt:  # a component that carries the wave
                    worst_a, worst_p = max(worst_a, abs(da)), max(worst_p, abs(dp))
            print(f"  {wave.name or wave.frequency_hz}: " + "; ".join(parts))
            if wave.amplitude_nt >= 1.0:  # the main waves are gated; weak ones are information
                ok &= worst_a <= args.max_amplitude_error and worst_p <= args.max_phase_error_deg
        print(f"  (limits for waves of 1 nT or more: {100 * args.max_amplitude_error:g}% amplitude, "
              f"{args.max_phase_error_deg:g} deg phase)")
    else:
        ok = False
    size = os.path.getsize(png)
    print(f"quicklook: {png} ({size} bytes)")
    ok &= size > 10000
    print("demo: OK" if ok else "demo: FAILED (see above)")
    return ok


# Quality bits (src/core/QualityFlags.hpp) that make a sample unusable for a wave fit: kEdge,
# kNoSpinFit, kSpinPhaseExtrapolated, kAttitudeMissing, kNoSpinModel.
UNUSABLE = (1 << 2) | (1 << 3) | (1 << 4) | (1 << 5) | (1 << 14)


def sinusoid(t, v, f):
    """Least-squares A cos(2 pi f t + p) on the samples: returns A e^{ip}."""
    w = 2 * np.pi * f * t
    basis = np.column_stack([np.cos(w), -np.sin(w)])
    x, *_ = np.linalg.lstsq(basis, v, rcond=None)
    return complex(x[0], x[1])


def pb_kind(col, name):
    return col.pb.EventKind.Value(name)


if __name__ == "__main__":
    sys.exit(main())
