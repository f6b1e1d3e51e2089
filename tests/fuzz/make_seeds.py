#!/usr/bin/env python3
"""Seed corpus for the libFuzzer targets, written into the build tree (never committed).

Usage: make_seeds.py OUTDIR [SOURCE_DIR]  ->  OUTDIR/fuzz_packet_decoder/*, OUTDIR/fuzz_raw_file_reader/*,
       OUTDIR/fuzz_ingest/*, OUTDIR/fuzz_daemon_config/* (the shipped configurations from SOURCE_DIR)

Packets come from tests/data/make_golden.py (the independent Python implementation of the ICD):
the golden packets, science packets of each compression mode at awkward sizes (n = 1, 2, odd,
even, 4096), each rejection reason once, and streams made of them with garbage, damage, cut
packets, duplicates and re-ordering. Fixed seed, so the corpus is the same on every machine.
"""
import os
import random
import struct
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "data"))
import make_golden as g  # noqa: E402

rng = random.Random(20240601)


def deltas(n, lo=-2048, hi=2047):
    return [rng.randint(lo, hi) for _ in range(n - 1)]


def science(apid, seq, t, sc, rate, comp, q, n, walk=50):
    """A valid science packet: a random walk that stays inside 0..65535."""
    blocks = []
    for _ in range(3):
        if comp == 2:
            blocks.append(struct.pack(f">{n}H", *[rng.randint(0, 65535) for _ in range(n)]))
            continue
        first = rng.randint(20000, 45000)
        ds, s = [], first
        unit = 1 << (q if comp == 1 else 0)
        for _ in range(n - 1):
            d = rng.randint(-walk, walk)
            if not 0 <= s + d * unit <= 65535:
                d = -d
            s += d * unit
            ds.append(d)
        blocks.append(g.pack12(first, ds))
    return g.science(apid, seq, t, 0, sc, rate, comp, q, n, blocks)


def sun(apid, seq, t, sc, period_us=4_000_000):
    return g.packet(apid, seq, t, 0x2000, bytes([0x02, sc]) + struct.pack(">I", period_us))


def attitude(apid, seq, t, sc, ra=123.5, dec=-62.0):
    return g.packet(apid, seq, t, 0, bytes([0x03, sc]) + struct.pack(">dd", ra, dec))


def with_crc(pkt):
    body = pkt[:-2]
    return body + struct.pack(">H", g.crc16_ccitt_false(body))


def mutate(pkt, at, value):
    b = bytearray(pkt)
    b[at] = value
    return with_crc(bytes(b))


T0 = 1_400_000_000  # CUC coarse seconds (TAI since 1958), 2002


def packets():
    out = dict(g.GOLDEN)
    for comp, q in ((0, 0), (1, 1), (1, 4), (2, 0)):
        for n in (1, 2, 3, 25, 100, 450):
            rate = 1 if n == 450 else 0
            out[f"science_c{comp}_q{q}_n{n}"] = science(0x101, n, T0, 1, rate, comp, q, n)
    out["science_c0_n4096"] = science(0x201, 1, T0, 2, 1, 0, 0, 4096)
    out["science_c2_n4096"] = science(0x301, 1, T0, 3, 1, 2, 0, 4096)
    out["science_slew"] = g.science(0x101, 7, T0, 0, 1, 0, 0, 0, 5, [
        g.pack12(30000, [2047, 2047, -2048, -2048]), g.pack12(0, [0, 0, 0, 0]),
        g.pack12(65535, [0, -1, 1, 0])])
    out["sun"] = sun(0x102, 3, T0, 1)
    out["attitude"] = attitude(0x103, 4, T0, 1)
    # One of each rejection the decoder can make by itself (ICD 8 plus header/field).
    good = g.GOLDEN["kGoldenDelta12"]
    out["reject_crc"] = good[:-1] + bytes([good[-1] ^ 1])
    out["reject_length_short"] = good[:5]
    out["reject_length_field"] = good + b"\x00"
    out["reject_header"] = mutate(good, 0, good[0] | 0x20)
    out["reject_apid"] = with_crc(bytes([0x08 | 0x07, 0xFF]) + good[2:])
    out["reject_kind"] = mutate(good, 12, 0x07)
    out["reject_spacecraft"] = mutate(good, 13, 5)
    out["reject_field_rate"] = mutate(good, 14, 2)
    out["reject_count_range"] = mutate(mutate(good, 17, 0), 18, 0)
    out["reject_block_length"] = mutate(good, 18, 5)
    out["reject_decoded_range"] = g.science(0x101, 1, T0, 0, 1, 0, 0, 0, 2, [
        g.pack12(65535, [1]), g.pack12(1, [0]), g.pack12(1, [0])])
    out["reject_attitude_nan"] = attitude(0x103, 5, T0, 1, dec=float("nan"))
    out["reject_sun_period"] = sun(0x102, 6, T0, 1, period_us=0)
    return out


def stream(n_packets, garbage=False, damage=False, cut=False, dup=False, swap=False):
    """A recorded stream of SC1 packets (NBR science every 4 s, a sun pulse per spin)."""
    parts = []
    for i in range(n_packets):
        comp = rng.choice((0, 0, 1, 2))
        parts.append(science(0x101, i, T0 + 4 * i, 1, 0, comp, 2 if comp == 1 else 0, 100))
        if i % 2 == 0:
            parts.append(sun(0x102, i // 2, T0 + 4 * i + 1, 1))
    if swap and len(parts) > 4:
        parts[2], parts[4] = parts[4], parts[2]
    if dup:
        parts.insert(3, parts[1])
    if damage:
        b = bytearray(parts[len(parts) // 2])
        b[30] ^= 0x40
        parts[len(parts) // 2] = bytes(b)
    if cut:
        parts[1] = parts[1][:40]
    out = b""
    for i, p in enumerate(parts):
        out += p
        if garbage and i % 3 == 1:
            out += bytes(rng.randrange(256) for _ in range(rng.randint(1, 40)))
    return out


def small_reorder_stream():
    """Small SC1 science packets with a missing sequence count: more are held than the re-order
    window (8) takes, so the window fills, then the missing one comes late. Under 1 KB, so that the
    long runs' smaller max_len (docs/reliability.md) keep this path in the corpus."""
    parts = [science(0x101, 0, T0, 1, 0, 0, 0, 2)]
    for seq in range(2, 13):
        comp = rng.choice((0, 1, 2))
        parts.append(science(0x101, seq, T0 + 4 * seq, 1, 0, comp, 1 if comp == 1 else 0, 2))
    parts.append(science(0x101, 1, T0 + 4, 1, 0, 0, 0, 2))
    return b"".join(parts)


def time_outlier_stream():
    """ICD 8 v1.2 (issue 19): SC1 one-second NBR packets with a time candidate that the next packet
    rejects (1 h ahead), a clock step back that the next two confirm, and SC1 sun pulses with one at
    CUC coarse 0xFFFFFFFF: the front end's candidate, outlier and time-step paths."""
    parts = []
    for seq in range(4):
        parts.append(science(0x101, seq, T0 + seq, 1, 0, 0, 0, 25))
        parts.append(sun(0x102, seq, T0 + 4 * seq, 1))
    parts.append(science(0x101, 4, T0 + 4 + 3600, 1, 0, 0, 0, 25))  # rejected: time_outlier
    parts.append(sun(0x102, 4, 0xFFFFFFFF, 1))                        # rejected: time_outlier
    for seq in range(5, 8):
        parts.append(science(0x101, seq, T0 + seq, 1, 0, 0, 0, 25))
        parts.append(sun(0x102, seq, T0 + 4 * seq, 1))
    for seq in range(8, 12):                                          # confirmed: a time step
        parts.append(science(0x101, seq, T0 - 10800 + seq, 1, 0, 0, 0, 25))
    return b"".join(parts)


def hbr_stream(sc=1, n_packets=6):
    """SC `sc`: attitude, NBR science, a switch to HBR, sun pulses: every front-end item kind."""
    base = 0x100 * sc
    parts = [attitude(base + 3, 0, T0, sc)]
    seq = 0
    for i in range(n_packets):
        parts.append(science(base + 1, seq, T0 + 4 * i, sc, 0, 0, 0, 100))
        seq += 1
        parts.append(sun(base + 2, i, T0 + 4 * i + 1, sc))
    t = T0 + 4 * n_packets
    for i in range(n_packets):
        parts.append(science(base + 1, seq, t + i, sc, 1, rng.choice((0, 1, 2)), 3, 450))
        seq += 1
    return b"".join(parts)


def hbr_small_packets(sc=1, n_packets=40, n=18):
    """SC `sc` at HBR in short packets (n samples, contiguous in time), with an attitude and sun
    pulses: with the fuzz target's 128-tap HBR kernel, once it is full every packet completes a few
    windows, small enough for the prepared live blocks (option bit 2 of fuzz_ingest)."""
    base = 0x100 * sc
    parts = [attitude(base + 3, 0, T0, sc), sun(base + 2, 0, T0, sc)]
    for i in range(n_packets):
        t = 1.0 + i * n / 450.0
        coarse = T0 + int(t)
        fine = int(round((t - int(t)) * 65536)) & 0xFFFF
        blocks = []
        for _ in range(3):
            first = rng.randint(20000, 45000)
            blocks.append(g.pack12(first, [rng.randint(-50, 50) for _ in range(n - 1)]))
        parts.append(g.science(base + 1, i, coarse, fine, sc, 1, 0, 0, n, blocks))
    parts.append(sun(base + 2, 1, T0 + 4, sc))
    return b"".join(parts)


def config_seeds(srcdir):
    """The shipped staffd configurations, and small variants that reach each section."""
    out = {}
    if srcdir:
        for rel in ("config/staffd.textproto", "deploy/container/staffd.textproto",
                    "deploy/kubernetes/config/staffd-sc1.textproto",
                    "deploy/kubernetes/config/staff-reprocess.textproto"):
            path = os.path.join(srcdir, rel)
            if os.path.exists(path):
                with open(path, "rb") as f:
                    out[rel.replace("/", "_")] = f.read()
    tables = os.path.join(srcdir or ".", "config", "transfer-functions")
    tf = f'transfer_functions {{ directory: "{tables}" }}\n'.encode()
    out["minimal"] = tf + b"spacecraft { id: 1 }\n"
    out["empty"] = b""
    out["overrides"] = tf + (b"spacecraft { id: 2 }\ncalibration { preset: \"themis\" "
                             b"nbr { nkern: 2048 nshift: 4 } hbr { f_cut_hz: 0.5 } }\n"
                             b"tracker { reorder_window_packets: 0 time_tolerance_ns: 5000 time_step_confirm_packets: 0 }\n"
                             b"output { block_seconds: 0.25 publish_gse: false }\n")
    out["apid_map"] = tf + (b"apid_map { apid: 0x181 spacecraft: 1 kind: SCIENCE }\n"
                            b"apid_map { apid: 0x182 spacecraft: 1 kind: SUN_PULSE }\n"
                            b"spacecraft { id: 1 }\n")
    # fuzz_daemon_config finding: a file-name component longer than NAME_MAX made is_directory throw.
    out["long_directory"] = b'transfer_functions { directory: "' + b"a" * 300 + b'" }\nspacecraft { id: 1 }\n'
    out["bad_field"] = tf + b"spacecraft { id: 7 }\nnot_a_field: 1\n"
    out["inputs"] = tf + (b"inputs { endpoint: \"tcp://127.0.0.1:5555\" kind: SUB }\n"
                          b"inputs { endpoint: \"ipc:///tmp/x\" kind: PULL }\nspacecraft { id: 3 }\n")
    return out


def main():
    outdir = sys.argv[1]
    srcdir = sys.argv[2] if len(sys.argv) > 2 else None
    dec = os.path.join(outdir, "fuzz_packet_decoder")
    raw = os.path.join(outdir, "fuzz_raw_file_reader")
    os.makedirs(dec, exist_ok=True)
    os.makedirs(raw, exist_ok=True)
    pk = packets()
    for name, data in pk.items():
        with open(os.path.join(dec, name), "wb") as f:
            f.write(data)
    streams = {
        "stream_plain": stream(8),
        "stream_garbage": stream(8, garbage=True),
        "stream_damaged": stream(8, damage=True),
        "stream_cut": stream(6, cut=True),
        "stream_dup_swap": stream(12, dup=True, swap=True),
        "stream_small_reorder_window": small_reorder_stream(),
        "stream_time_outlier": time_outlier_stream(),
        "stream_truncated_tail": stream(4)[:-17],
        "stream_all_packets": b"".join(pk.values()),
        "garbage_only": bytes(rng.randrange(256) for _ in range(300)),
    }
    for name, data in streams.items():
        with open(os.path.join(raw, name), "wb") as f:
            f.write(data)
        # Multi-packet inputs drive the decoder target's front-end half as well.
        if len(data) < 20000:
            with open(os.path.join(dec, name), "wb") as f:
                f.write(data)
    for name in ("kGoldenDelta12", "kGoldenSunPulse", "science_c2_n4096"):
        with open(os.path.join(raw, name), "wb") as f:
            f.write(pk[name])
    # The whole ingest path: octet 0 selects replay or live framing and latency (fuzz_ingest.cpp).
    ingest = os.path.join(outdir, "fuzz_ingest")
    os.makedirs(ingest, exist_ok=True)
    streams["hbr_sc1"] = hbr_stream(1)
    streams["hbr_sc3"] = hbr_stream(3, 4)
    streams["two_spacecraft"] = hbr_stream(2, 3) + hbr_stream(4, 3)
    for name, data in streams.items():
        for opt in (0, 3):
            with open(os.path.join(ingest, f"{name}_{opt}"), "wb") as f:
                f.write(bytes([opt]) + data)
    # Live framing and latency with the idle-time preparation (option bits 0, 1, 2).
    for name, data in (("hbr_small_packets", hbr_small_packets()), ("hbr_sc1", streams["hbr_sc1"])):
        with open(os.path.join(ingest, f"{name}_7"), "wb") as f:
            f.write(bytes([7]) + data)
    cfg = os.path.join(outdir, "fuzz_daemon_config")
    os.makedirs(cfg, exist_ok=True)
    for name, data in config_seeds(srcdir).items():
        with open(os.path.join(cfg, name), "wb") as f:
            f.write(data)


if __name__ == "__main__":
    main()
