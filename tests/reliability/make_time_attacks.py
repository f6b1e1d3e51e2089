#!/usr/bin/env python3
"""The attacks of issue 19 item 1 (ICD 8 v1.2, "Time and count together"), written as raw packet
files by the independent encoder of tests/data/make_golden.py (bit-by-bit CRC, explicit bit
packing, from the ICD alone), for tests/reliability/TimeOutlier_test.cpp.

Usage: make_time_attacks.py OUTDIR

Writes OUTDIR/<attack>.dwp (the packets in the order they are sent, concatenated; each is one
ZeroMQ message) and OUTDIR/manifest.txt, a line-oriented description of what a correct receiver
must make of each attack, derived from the ICD rules:

    attack NAME SC FILE
    science COUNT COARSE FINE N       a genuine science packet (NBR), in stream order
    pulse COUNT COARSE FINE           a genuine sun pulse
    expect KEY VALUE                  rejected.<reason>, time_steps, missing_samples, segments

Every stream: spacecraft SC, NBR (25 samples/s), one packet of 25 samples a second, a sun pulse
every 4.000000 s (0.37 s after the start of a second), all times CUC (TAI seconds since 1958).
"""
import math
import os
import struct
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "data"))
from make_golden import pack12, packet, science  # noqa: E402  (the independent encoder)

TICKS = 65536                 # CUC fine units per second (ICD 3)
START = 1_861_920_000 * TICKS  # 2017-01-01 (TAI seconds since 1958), in ticks
HOUR = 3600 * TICKS
COARSE_MAX = 0xFFFFFFFF
N = 25                         # samples per packet: one second at NBR
SPIN = 4 * TICKS               # 4 s
FIRST_PULSE = round(0.37 * TICKS)


def cuc(ticks):
    return ticks // TICKS, ticks % TICKS


def counts(t_s, comp):
    """TM counts of a smooth field: deltas far inside the 12-bit range (no slew limiting)."""
    return 32768 + round(2000 * math.sin(2 * math.pi * 0.25 * t_s + comp) + 300 * math.sin(2 * math.pi * 3 * t_s + 2 * comp))


def science_packet(sc, seq, ticks, second):
    """NBR packet of N samples, 12-bit delta compression; the samples of stream second `second`."""
    blocks = []
    for comp in range(3):
        c = [counts(second + k / N, comp) for k in range(N)]
        blocks.append(pack12(c[0], [c[k] - c[k - 1] for k in range(1, N)]))
    coarse, fine = cuc(ticks)
    return science(0x100 * sc + 1, seq % 16384, coarse, fine, sc, 0, 0, 0, N, blocks)


def pulse_packet(sc, seq, ticks):
    coarse, fine = cuc(ticks)
    return packet(0x100 * sc + 2, seq % 16384, coarse, fine, bytes([0x02, sc]) + struct.pack(">I", 4_000_000))


class Stream:
    """A spacecraft's packets in sending order, and what is genuine in them."""

    def __init__(self, name, sc):
        self.name, self.sc = name, sc
        self.sent = []      # (send order key, bytes)
        self.genuine = []   # manifest lines of the genuine packets
        self.expect = {}

    def add_science(self, seq, ticks, second, genuine, key):
        """`key`: when it is sent (ticks); a packet is sent once its last sample is taken."""
        self.sent.append((key, science_packet(self.sc, seq, ticks, second)))
        if genuine:
            coarse, fine = cuc(ticks)
            self.genuine.append(f"science {seq % 16384} {coarse} {fine} {N}")

    def add_pulse(self, seq, ticks, genuine, key):
        self.sent.append((key, pulse_packet(self.sc, seq, ticks)))
        if genuine:
            coarse, fine = cuc(ticks)
            self.genuine.append(f"pulse {seq % 16384} {coarse} {fine}")


def clean_stream(name, sc, seconds, science_time=None, skip_science=(), pulse_time=None, skip_pulses=()):
    """Science packet s (count s) of second s, sent when its last sample is taken; pulses every spin.
    science_time(s) / pulse_time(k): the packet's time in ticks (default: the true time)."""
    st = Stream(name, sc)
    for s in range(seconds):
        if s in skip_science:
            continue
        true = START + s * TICKS
        st.add_science(s, science_time(s) if science_time else true, s, True, true + TICKS)
    k = 0
    while FIRST_PULSE + k * SPIN < seconds * TICKS:
        true = START + FIRST_PULSE + k * SPIN
        if k not in skip_pulses:
            st.add_pulse(k, pulse_time(k) if pulse_time else true, True, true)
        k += 1
    return st


def main():
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    streams = []

    # SC1: 30 packets, then one with the next count (30) and a time 1 h ahead, then 89 packets
    # (31..119) from the old time base: packet 30 is the damaged one (its samples are lost, a gap
    # of one packet), every other packet is genuine.
    a = clean_stream("forward_hour", 1, 120, skip_science={30})
    a.add_science(30, START + 30 * TICKS + HOUR, 30, False, START + 31 * TICKS)
    a.expect = {"rejected.time_outlier": 1, "rejected.late": 0, "time_steps": 0, "missing_samples": N, "segments": 2}
    streams.append(a)

    # SC2: the on-board clock reset: counts follow on, from packet 30 on every time is 3 h back
    # (70 packets), the sun pulses with it. Everything is genuine: one time step each stream.
    reset_at = 30 * TICKS
    b = clean_stream("clock_reset_3h_back", 2, 100,
                     science_time=lambda s: START + s * TICKS - (3 * HOUR if s >= 30 else 0),
                     pulse_time=lambda k: START + FIRST_PULSE + k * SPIN - (3 * HOUR if FIRST_PULSE + k * SPIN >= reset_at else 0))
    b.expect = {"rejected.time_outlier": 0, "rejected.late": 0, "time_steps": 2, "missing_samples": 0, "segments": 2}
    streams.append(b)

    # SC3: as SC1 with the damaged packet at CUC coarse 0xFFFFFFFF (2094).
    c = clean_stream("cuc_coarse_max", 3, 120, skip_science={30})
    c.add_science(30, COARSE_MAX * TICKS, 30, False, START + 31 * TICKS)
    c.expect = {"rejected.time_outlier": 1, "rejected.late": 0, "time_steps": 0, "missing_samples": N, "segments": 2}
    streams.append(c)

    # SC4: a sun pulse at CUC coarse 0xFFFFFFFF with the next count (pulse 8, at 32.37 s), then the
    # pulses from the old time base (9, 10, ...): pulse 8 is the damaged one.
    d = clean_stream("sun_pulse_coarse_max", 4, 120, skip_pulses={8})
    d.add_pulse(8, COARSE_MAX * TICKS, False, START + FIRST_PULSE + 8 * SPIN)
    d.expect = {"rejected.time_outlier": 1, "rejected.late": 0, "time_steps": 0, "missing_samples": 0, "segments": 1}
    streams.append(d)

    with open(os.path.join(out, "manifest.txt"), "w") as m:
        for st in streams:
            st.sent.sort(key=lambda e: e[0])  # stable: sending order by the time each is complete
            path = st.name + ".dwp"
            with open(os.path.join(out, path), "wb") as f:
                for _, b in st.sent:
                    f.write(b)
            m.write(f"attack {st.name} {st.sc} {path}\n")
            for line in st.genuine:
                m.write(line + "\n")
            for k, v in st.expect.items():
                m.write(f"expect {k} {v}\n")


if __name__ == "__main__":
    main()
