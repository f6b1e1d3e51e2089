#!/usr/bin/python3
"""A stand-in for staffd's output for the quicklook test (until the daemon exists): binds an XPUB
socket and publishes WaveformBlock / DcField / Spectrum / Event / Status messages on the real topics
(two frames [topic][protobuf], docs/topics.md) with correct headers, following a fixed scenario
that exercises everything the quicklook must notice:

  run A  NBR segment 1, 0-8 s: 3 NaN samples, EDGE at both ends, FLAGGED_IN_WINDOW for 0.5 s
         input gap 8-10 s (GAP event, 50 samples), NBR segment 2, 10-16 s, one waveform message
         not sent (a subscriber drop: sequence and first_sample_index both jump)
         rate change at 16 s (MODE_CHANGE), HBR segment 3, 16-22 s with a 60 Hz burst
  run B  a daemon restart (new run_id, sequences and indices from 0): HBR 24-30 s

The field is a spin-plane DC field (B_perp about 20 nT, slowly rotating phase) included in SR2 X/Y,
a 1 Hz left-hand circular wave of 0.5 nT in the spin plane with 0.2 nT along Z, and sensor noise
shaped to the quicklook's sensitivity curve. Spectra are Welch PSDs (Hann, 50% overlap) of the
last 4 s of the segment, every 2 s of data. Pacing: data time / --speed. The retained topics
(staff.status, dc.sr2) are re-sent to late joiners, as the real publisher does.

--truth FILE writes what the scenario contains (the counts a correct subscriber must find).
After the scenario it keeps sending staff.status once a second until SIGINT/SIGTERM, or exits
after --linger seconds.
"""

import argparse
import json
import os
import secrets
import signal
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SRC = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(SRC, "services", "quicklook"))
from staffql import quality, sensitivity, tt2000  # noqa: E402

T0_UTC = "2001-08-03T12:00:00Z"   # a quiet lobe interval of the paper's Fig. 9
BLOCK_S = 0.5
SPECTRA_EVERY_S = 2.0
SPECTRA_SPAN_S = 4.0
NFFT = {1: 64, 2: 512}
FS = {1: 25.0, 2: 450.0}


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--endpoint", required=True, help="XPUB bind endpoint, e.g. tcp://127.0.0.1:5556")
    p.add_argument("--sc", type=int, default=1)
    p.add_argument("--speed", type=float, default=1.0, help="data seconds per wall second")
    p.add_argument("--python-dir", default=os.environ.get("STAFF_PYTHON_DIR", os.path.join(SRC, "build", "python")))
    p.add_argument("--wait-subscriber", type=float, default=30.0, metavar="SECONDS",
                   help="wait up to this long for a subscription to the waveform topic before starting")
    p.add_argument("--truth", help="write the scenario's expected counts (JSON) here")
    p.add_argument("--linger", type=float, default=None, help="exit this long after the scenario")
    p.add_argument("--seed", type=int, default=20010803)
    return p.parse_args()


def welch(x, fs, nfft):
    """One-sided Welch PSD (Hann window, 50% overlap, mean removed per segment): (f, psd, segments)."""
    w = np.hanning(nfft)
    step = nfft // 2
    segs = [x[i:i + nfft] for i in range(0, len(x) - nfft + 1, step)]
    acc = np.zeros(nfft // 2 + 1)
    for s in segs:
        X = np.fft.rfft(w * (s - s.mean()))
        acc += np.abs(X) ** 2
    psd = acc / len(segs) * 2.0 / (fs * np.sum(w ** 2))
    psd[0] /= 2.0
    psd[-1] /= 2.0
    return np.fft.rfftfreq(nfft, 1.0 / fs), psd, len(segs)


def shaped_noise(rng, n, fs):
    """n samples of noise whose one-sided PSD follows the sensitivity curve (nT^2/Hz)."""
    w = rng.standard_normal(n)
    f = np.fft.rfftfreq(n, 1.0 / fs)
    amp = np.sqrt(sensitivity.psd_nt2_per_hz(np.maximum(f, 0.1)) * fs / 2.0)
    return np.fft.irfft(np.fft.rfft(w) * amp, n)


class Segment:
    def __init__(self, rng, rate, t_start_s, t_stop_s, burst=False):
        self.rate = rate
        fs = FS[rate]
        self.n = int(round((t_stop_s - t_start_s) * fs))
        ts = t_start_s + np.arange(self.n) / fs
        self.t_s = ts
        phi = np.deg2rad(30.0 + 2.0 * ts)                         # slowly rotating DC direction
        self.b_perp = 20.0 + 0.5 * np.sin(2 * np.pi * ts / 60.0)
        wave = 0.5 * np.stack([np.cos(2 * np.pi * ts), -np.sin(2 * np.pi * ts)])  # left-hand, 1 Hz
        b = np.zeros((self.n, 3))
        b[:, 0] = self.b_perp * np.cos(phi) + wave[0] + shaped_noise(rng, self.n, fs)
        b[:, 1] = self.b_perp * np.sin(phi) + wave[1] + shaped_noise(rng, self.n, fs)
        b[:, 2] = 0.2 * np.sin(2 * np.pi * ts + 0.3) + shaped_noise(rng, self.n, fs)
        if burst:
            env = np.exp(-0.5 * ((ts - (t_start_s + 3.0)) / 0.8) ** 2)
            b[:, 0] += 0.3 * env * np.cos(2 * np.pi * 60.0 * ts)
            b[:, 1] += 0.3 * env * np.sin(2 * np.pi * 60.0 * ts)
        self.b = b
        self.phase = np.rad2deg(np.arctan2(np.sin(phi), np.cos(phi)))
        q = np.zeros(self.n, np.uint32)
        edge = int(1.0 * fs)
        q[:edge] |= quality.EDGE
        q[-edge:] |= quality.EDGE
        self.q = q


class Publisher:
    def __init__(self, zmq, pb, endpoint, sc, speed):
        self.zmq, self.pb, self.sc, self.speed = zmq, pb, sc, speed
        self.ctx = zmq.Context()
        self.sock = self.ctx.socket(zmq.XPUB)
        self.sock.setsockopt(zmq.XPUB_VERBOSE, 1)
        self.sock.setsockopt(zmq.SNDHWM, 100000)
        self.sock.setsockopt(zmq.LINGER, 2000)
        self.sock.bind(endpoint)
        self.retained = {}          # topic -> serialized last message (status, dc)
        self.seq = {}
        self.run_id = ""
        self.calibration_id = secrets.token_hex(8)
        self.subscriptions = []
        self.wall0 = None
        self.data0 = None

    def new_run(self):
        self.run_id = secrets.token_hex(8)
        self.seq = {}

    def service_subscriptions(self):
        while True:
            try:
                m = self.sock.recv(self.zmq.NOBLOCK)
            except self.zmq.Again:
                return
            if m and m[0] == 1:
                prefix = m[1:].decode("ascii", "replace")
                self.subscriptions.append(prefix)
                for topic, payload in self.retained.items():
                    if topic.startswith(prefix):
                        self.sock.send_multipart([topic.encode(), payload])

    def wait_subscriber(self, topic, timeout):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.service_subscriptions()
            if any(topic.startswith(s) for s in self.subscriptions):
                return True
            time.sleep(0.02)
        return False

    def pace(self, data_t_s):
        """Sleep until data time data_t_s is due at the configured speed."""
        if self.wall0 is None:
            self.wall0, self.data0 = time.monotonic(), data_t_s
        due = self.wall0 + (data_t_s - self.data0) / self.speed
        while True:
            self.service_subscriptions()
            left = due - time.monotonic()
            if left <= 0:
                return
            time.sleep(min(left, 0.05))

    def header(self, msg, topic, rate, first_index, first_t_ns, skip=False):
        h = msg.header
        h.schema_version = 1
        h.spacecraft = self.sc if topic != "staff.status" else 0
        h.rate = rate
        h.mode = self.pb.LIVE
        h.run_id = self.run_id
        h.sequence = self.seq.get(topic, 0)
        self.seq[topic] = h.sequence + 1
        h.first_sample_index = first_index
        h.first_sample_tt2000_ns = int(first_t_ns)
        h.sample_rate_hz = FS.get(rate, 0.0)
        h.calibration_id = self.calibration_id
        h.published_unix_ns = time.time_ns()

    def send(self, topic, msg, retain=False):
        payload = msg.SerializeToString()
        self.sock.send_multipart([topic.encode(), payload])
        if retain:
            self.retained[topic] = payload

    def close(self):
        self.sock.close()
        self.ctx.term()


def main():
    args = parse_args()
    sys.path.insert(0, args.python_dir)
    import zmq
    from staff.v1 import messages_pb2 as pb

    stop = {"flag": False}
    signal.signal(signal.SIGTERM, lambda *_: stop.update(flag=True))
    signal.signal(signal.SIGINT, lambda *_: stop.update(flag=True))

    rng = np.random.default_rng(args.seed)
    t0_ns = tt2000.parse_iso_utc(T0_UTC)
    sc = args.sc
    topic = {k: f"staff.sc{sc}.{k}" for k in ("wf.sr2", "dc.sr2", "spectra.sr2", "event")}
    pub = Publisher(zmq, pb, args.endpoint, sc, args.speed)
    if not pub.wait_subscriber(topic["wf.sr2"], args.wait_subscriber):
        print(f"fake_publisher: no subscriber to {topic['wf.sr2']} within {args.wait_subscriber} s; "
              "publishing anyway", file=sys.stderr)

    runs = [  # (segments, where to drop one waveform message)
        [(1, 0.0, 8.0, False), (1, 10.0, 16.0, False), (2, 16.0, 22.0, True)],
        [(2, 24.0, 30.0, False)],
    ]
    drop_at = (0, 1, 4)  # run 0, segment 1, block 4: not sent
    nan_at = (0, 0, 3.0)  # run 0, segment 0, at 3 s: three NaN samples in Bx
    caution_at = (0, 0, 5.0)
    truth = {"spacecraft": sc, "run_changes": len(runs) - 1, "rate_changes": 1, "sequence_gaps": 1,
             "missed_messages": 1, "index_discontinuities": 1, "index_missing_samples": 0,
             "time_gaps": 1, "time_gap_samples": 50, "nan_samples": 3, "segment_changes": 2,
             "daemon_gap_samples": 50, "rates_seen": ["NBR", "HBR"], "samples_sent": 0}

    status_next = 0.0
    packets = 0
    for r, segments in enumerate(runs):
        pub.new_run()
        index = 0
        prev_rate = None
        for s, (rate, ta, tb, burst) in enumerate(segments):
            seg = Segment(rng, rate, ta, tb, burst)
            fs = FS[rate]
            if (r, s) == nan_at[:2]:
                k = int((nan_at[2] - ta) * fs)
                seg.b[k:k + 3, 0] = np.nan
            if (r, s) == caution_at[:2]:
                k = int((caution_at[2] - ta) * fs)
                seg.q[k:k + int(0.5 * fs)] |= quality.FLAGGED_IN_WINDOW
            seg_no = s + 1

            def event(kind, t_s, **fields):
                ev = pb.Event()
                pub.header(ev, topic["event"], rate, index, t0_ns + int(t_s * 1e9))
                ev.kind = kind
                ev.tt2000_ns = t0_ns + int(t_s * 1e9)
                ev.segment = seg_no
                for k2, v in fields.items():
                    setattr(ev, k2, v)
                pub.send(topic["event"], ev)

            if s > 0 and segments[s - 1][2] < ta:
                gap = int(round((ta - segments[s - 1][2]) * fs))
                event(pb.GAP, ta, missing_samples=gap, reason="sequence jump", detail=f"{gap} samples missing")
            if prev_rate is not None and prev_rate != rate:
                event(pb.MODE_CHANGE, ta, previous_rate=prev_rate, reason="rate change")
            event(pb.SEGMENT_START, ta, reason="start" if s == 0 else "gap" if prev_rate == rate else "rate change")
            if s == 0:
                event(pb.SPIN_MODEL_START, ta, detail="first sun pulse")
            prev_rate = rate

            nblk = int(round(BLOCK_S * fs))
            next_dc = ta
            next_spec = ta + SPECTRA_SPAN_S
            for bi, a in enumerate(range(0, seg.n, nblk)):
                if stop["flag"]:
                    break
                e = min(a + nblk, seg.n)
                pub.pace(seg.t_s[e - 1])
                tt = t0_ns + (seg.t_s[a:e] * 1e9).astype(np.int64)
                wf = pb.WaveformBlock()
                pub.header(wf, topic["wf.sr2"], rate, index + a, tt[0])
                wf.frame = pb.SR2
                wf.dc_included = True
                wf.segment = seg_no
                wf.tt2000_ns.extend(tt.tolist())
                wf.bx_nt.extend(seg.b[a:e, 0].tolist())
                wf.by_nt.extend(seg.b[a:e, 1].tolist())
                wf.bz_nt.extend(seg.b[a:e, 2].tolist())
                wf.quality.extend(seg.q[a:e].tolist())
                if (r, s, bi) != drop_at:
                    pub.send(topic["wf.sr2"], wf)
                    truth["samples_sent"] += e - a
                else:
                    truth["index_missing_samples"] = e - a
                while next_dc <= seg.t_s[e - 1]:
                    k = min(int((next_dc - ta) * fs), seg.n - 1)
                    dc = pb.DcField()
                    pub.header(dc, topic["dc.sr2"], rate, index + k, t0_ns + int(seg.t_s[k] * 1e9))
                    dc.tt2000_ns = t0_ns + int(seg.t_s[k] * 1e9)
                    dc.b_perp_nt = float(seg.b_perp[k])
                    dc.phase_deg = float(seg.phase[k])
                    dc.bx_sr2_nt = float(seg.b_perp[k] * np.cos(np.deg2rad(seg.phase[k])))
                    dc.by_sr2_nt = float(seg.b_perp[k] * np.sin(np.deg2rad(seg.phase[k])))
                    dc.theta_deg = 0.4
                    dc.spin_period_s = 4.0 + 1e-4 * r
                    dc.quality = int(seg.q[k] & quality.EDGE)
                    pub.send(topic["dc.sr2"], dc, retain=True)
                    next_dc += 1.0
                while next_spec <= seg.t_s[e - 1] + 1e-9:
                    k1 = min(int(round((next_spec - ta) * fs)), seg.n)
                    k0 = max(0, k1 - int(SPECTRA_SPAN_S * fs))
                    if k1 - k0 >= NFFT[rate]:
                        sp = pb.Spectrum()
                        pub.header(sp, topic["spectra.sr2"], rate, index + k0, t0_ns + int(seg.t_s[k0] * 1e9))
                        sp.start_tt2000_ns = t0_ns + int(seg.t_s[k0] * 1e9)
                        sp.end_tt2000_ns = t0_ns + int(seg.t_s[k1 - 1] * 1e9)
                        x = seg.b[k0:k1].copy()
                        for comp in range(3):  # the daemon's spectra never see NaN: bridge them
                            bad = ~np.isfinite(x[:, comp])
                            if bad.any():
                                x[bad, comp] = np.interp(np.flatnonzero(bad), np.flatnonzero(~bad), x[~bad, comp])
                        for comp, field in enumerate(("psd_x_nt2_per_hz", "psd_y_nt2_per_hz", "psd_z_nt2_per_hz")):
                            f, p, nseg = welch(x[:, comp], fs, NFFT[rate])
                            getattr(sp, field).extend(p.tolist())
                        sp.frequency_hz.extend(f.tolist())
                        sp.averaged_segments = nseg
                        sp.nfft = NFFT[rate]
                        sp.window = "hann"
                        pub.send(topic["spectra.sr2"], sp)
                    next_spec += SPECTRA_EVERY_S
                packets += 1
                if seg.t_s[e - 1] >= status_next:
                    st = pb.Status()
                    pub.header(st, "staff.status", 0, 0, 0)
                    st.uptime_s = seg.t_s[e - 1] - (0.0 if r == 0 else 24.0)
                    st.messages_offered = packets
                    st.version = "fake_publisher"
                    s1 = st.spacecraft.add()
                    s1.spacecraft = sc
                    s1.rate = rate
                    s1.samples_decoded = index + e
                    s1.b_perp_nt = float(seg.b_perp[e - 1])
                    s1.spin_period_s = 4.0
                    pub.send("staff.status", st, retain=True)
                    status_next += 1.0
            index += seg.n
            ev_end = pb.Event()
            pub.header(ev_end, topic["event"], rate, index, t0_ns + int(tb * 1e9))
            ev_end.kind = pb.SEGMENT_END
            ev_end.segment = seg_no
            ev_end.samples = seg.n
            pub.send(topic["event"], ev_end)
        status_next = 0.0 if r + 1 < len(runs) else status_next
        if stop["flag"]:
            break

    if args.truth:
        with open(args.truth, "w") as f:
            json.dump(truth, f, indent=1, sort_keys=True)
    print(f"fake_publisher: scenario sent ({truth['samples_sent']} waveform samples); "
          f"subscriptions seen: {sorted(set(pub.subscriptions))}", file=sys.stderr, flush=True)
    end = None if args.linger is None else time.monotonic() + args.linger
    next_status = time.monotonic()
    while not stop["flag"] and (end is None or time.monotonic() < end):
        pub.service_subscriptions()
        if time.monotonic() >= next_status:  # idle daemon: heartbeat only
            st = pb.Status()
            pub.header(st, "staff.status", 0, 0, 0)
            st.messages_offered = packets
            st.input_done = True
            st.version = "fake_publisher"
            pub.send("staff.status", st, retain=True)
            next_status += 1.0
        time.sleep(0.05)
    pub.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
