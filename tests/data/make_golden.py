#!/usr/bin/env python3
"""Golden packets for tests/telemetry/PacketDecoder_test.cpp, written from the ICD alone.

This is an independent implementation (bit-by-bit CRC, explicit bit packing) of
../shared/spec/dwp-telemetry-icd.md sections 2-7 and 10; it prints each packet as C++ byte
initialisers. The expected decoded values in the test were worked out by hand from the
field values below (see the comments there).
"""
import struct


def crc16_ccitt_false(data: bytes) -> int:
    crc = 0xFFFF
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
            crc &= 0xFFFF
    return crc


assert crc16_ccitt_false(b"123456789") == 0x29B1  # ICD 7 check value


def primary(apid, seq, data_len):
    w0 = (0 << 13) | (0 << 12) | (1 << 11) | apid   # version 0, type 0, secondary header 1
    w1 = (3 << 14) | seq                              # unsegmented
    return struct.pack(">HHH", w0, w1, data_len - 1)


def pack12(first, deltas):
    bits = format(first, "016b") + "".join(format(d & 0xFFF, "012b") for d in deltas)
    bits += "0" * (-len(bits) % 8)                    # pad the last octet with zero bits
    return int(bits, 2).to_bytes(len(bits) // 8, "big")


def packet(apid, seq, coarse, fine, body):
    data = struct.pack(">IH", coarse, fine) + body
    pkt = primary(apid, seq, len(data) + 2) + data
    return pkt + struct.pack(">H", crc16_ccitt_false(pkt))


def science(apid, seq, coarse, fine, sc, rate, comp, q, n, blocks):
    return packet(apid, seq, coarse, fine, bytes([0x01, sc, rate, comp, q]) + struct.pack(">H", n) + b"".join(blocks))


def fgm(apid, seq, coarse, fine, sc, period_us, vectors, n=None):
    """ICD 10: kind 0x04, sc, sample period (u32, us), n (u16), then Bx By Bz per vector as
    big-endian IEEE-754 binary32. `n` overrides the count field (length mismatches)."""
    body = bytes([0x04, sc]) + struct.pack(">IH", period_us, len(vectors) if n is None else n)
    for v in vectors:
        body += b"".join(struct.pack(">f", c) for c in v)
    return packet(apid, seq, coarse, fine, body)


# The FGM vectors of kGoldenFgm (the test checks the decoded bits against struct's binary32 of
# these, printed by `make_golden.py --fgm-bits`): exact values, a rounded one, a NaN (a vector FGM
# flagged invalid), -0.0, a subnormal and the largest binary32.
FGM_VECTORS = [(1.5, -2.25, 30000.0), (float("nan"), 0.0, -0.0), (1e-40, 123.456, -3.4028234663852886e38)]

GOLDEN = {
    # 12-bit delta, SC1 NBR, n = 4: x 32768 +1 -1 +2047, y 4096 +0 +5 -2048, z 65535 -1 -2 -3
    "kGoldenDelta12": science(0x101, 5, 0x4F0A1B2C, 0x8000, 1, 0, 0, 0, 4,
                              [pack12(32768, [1, -1, 2047]), pack12(4096, [0, 5, -2048]),
                               pack12(65535, [-1, -2, -3])]),
    # coarse delta q = 2, SC2 HBR, n = 3: x 1000 +3 -4, y 2000 0 0, z 3000 +2047 -2048 (units of 4)
    "kGoldenCoarse": science(0x202 - 1, 16383, 1325419168, 0, 2, 1, 1, 2, 3,
                             [pack12(1000, [3, -4]), pack12(2000, [0, 0]), pack12(3000, [2047, -2048])]),
    # raw 16-bit, SC4 NBR, n = 2
    "kGoldenRaw": science(0x401, 0, 1325419169, 1, 4, 0, 2, 0, 2,
                          [struct.pack(">HH", 0x0000, 0x1234), struct.pack(">HH", 0xFFFF, 0x8000),
                           struct.pack(">HH", 0x0001, 0xFFFE)]),
    # sun pulse, SC1, spin period 4.000000 s
    "kGoldenSunPulse": packet(0x102, 77, 1325419170, 0x4000, bytes([0x02, 1]) + struct.pack(">I", 4_000_000)),
    # attitude, SC1, RA 123.5 deg, Dec -45.25 deg
    "kGoldenAttitude": packet(0x103, 9, 1325419171, 0, bytes([0x03, 1]) + struct.pack(">dd", 123.5, -45.25)),
    # FGM vector packet (ICD 10), SC3 on APID 0x304, count 42, 22.4 Hz (44643 us), n = 3
    "kGoldenFgm": fgm(0x304, 42, 1325419172, 0x2000, 3, 44643, FGM_VECTORS),
    # rejections (ICD 10): sample period 0; n = 0; n = 2049 (no vectors: n is checked before the
    # length); n = 3 with two vectors; spacecraft 5
    "kGoldenFgmPeriod0": fgm(0x304, 43, 1325419172, 0x2000, 3, 0, FGM_VECTORS),
    "kGoldenFgmN0": fgm(0x304, 44, 1325419172, 0x2000, 3, 44643, [], n=0),
    "kGoldenFgmN2049": fgm(0x304, 45, 1325419172, 0x2000, 3, 44643, [], n=2049),
    "kGoldenFgmShort": fgm(0x304, 46, 1325419172, 0x2000, 3, 44643, FGM_VECTORS[:2], n=3),
    "kGoldenFgmSc5": fgm(0x304, 47, 1325419172, 0x2000, 5, 44643, FGM_VECTORS),
}

if __name__ == "__main__":
    import sys
    if "--fgm-bits" in sys.argv:
        for v in FGM_VECTORS:
            print(", ".join(f"0x{struct.unpack('>I', struct.pack('>f', c))[0]:08X}" for c in v))
        sys.exit(0)
    for name, pkt in GOLDEN.items():
        body = ", ".join(f"0x{b:02X}" for b in pkt)
        print(f"const std::vector<std::uint8_t> {name} = {{{body}}};")
