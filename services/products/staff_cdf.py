#!/usr/bin/python3
"""Minimal CDF reader for the product files of `staff calibrate --out X.cdf` (docs/products.md).

Debian packages no CDF reader for Python (spacepy and cdflib are not in Debian 12), so this module
reads the subset of CDF 3 that the project writes (src/products/CdfFile.cpp): single file,
zVariables, row-major, uncompressed or GZIP per variable, data in IBMPC or network encoding. It
follows the CDF Internal Format Description; it is not a general CDF library (no rVariables,
sparse records, RLE/Huffman compression or multi-file CDFs: those raise ValueError).

    import staff_cdf
    cdf = staff_cdf.read("burst.cdf")
    cdf.attrs["frame"], cdf["b"].values.shape, cdf["b"].attrs["UNITS"]
    staff_cdf.tt2000_to_datetime64(cdf["time_tt2000"].values)   # UTC, leap seconds applied

usage as a program: staff_cdf.py FILE.cdf   (lists the variables and attributes)
"""

import gzip
import struct
import sys

import numpy as np

_TYPES = {1: "i1", 2: "i2", 4: "i4", 8: "i8", 11: "u1", 12: "u2", 14: "u4", 21: "f4", 22: "f8",
          31: "f8", 33: "i8", 41: "i1", 44: "f4", 45: "f8", 51: "S1", 52: "S1"}
TT2000 = 33


class Variable:
    def __init__(self, name, data_type, values, attrs, record_varying):
        self.name, self.data_type, self.values, self.attrs = name, data_type, values, attrs
        self.record_varying = record_varying


class Cdf:
    def __init__(self):
        self.attrs, self.variables = {}, {}

    def __getitem__(self, name):
        return self.variables[name]


def _be(buf, off, fmt):
    return struct.unpack_from(">" + fmt, buf, off)


def read(path):
    with open(path, "rb") as f:
        buf = f.read()
    magic1, magic2 = _be(buf, 0, "II")
    if magic1 != 0xCDF30001:
        raise ValueError(f"{path}: not a CDF 3 file (magic {magic1:#x})")
    if magic2 != 0x0000FFFF:
        raise ValueError(f"{path}: a compressed CDF file (whole-file compression) is not supported")
    cdr = 8
    gdr_off, version, release, encoding, flags = _be(buf, cdr + 12, "qiiii")
    if not flags & 2:
        raise ValueError(f"{path}: multi-file CDF not supported")
    if not flags & 1:
        raise ValueError(f"{path}: column-major CDF not supported")
    endian = "<" if encoding in (6, 13, 16, 17, 19) else ">"
    rvdr, zvdr, adr, _eof, nrvars, numattr, _rmax, _rdims, nzvars = _be(buf, gdr_off + 12, "qqqqiiiii")
    if nrvars:
        raise ValueError(f"{path}: rVariables not supported")

    def value(dtype_code, num_elems, off, count=1):
        t = _TYPES.get(dtype_code)
        if t is None:
            raise ValueError(f"{path}: data type {dtype_code} not supported")
        if t == "S1":
            raw = buf[off:off + num_elems]
            try:
                return raw.decode("utf-8")
            except UnicodeDecodeError:
                return raw.decode("latin-1")
        return np.frombuffer(buf, dtype=endian + t, count=num_elems * count, offset=off)

    cdf = Cdf()
    vars_by_num = []
    off = zvdr
    for _ in range(nzvars):
        (nxt, dtype, maxrec, vxr_head, _tail, vflags, _srec, _b, _c, _f, num_elems, num, cpr, _bf) = _be(
            buf, off + 12, "qiiqqiiiiiiiqi")
        name = buf[off + 84:off + 340].split(b"\0", 1)[0].decode()
        ndims = _be(buf, off + 340, "i")[0]
        dims = list(_be(buf, off + 344, "i" * ndims)) if ndims else []
        compressed = bool(vflags & 4)
        if compressed:
            ctype = _be(buf, cpr + 12, "i")[0]
            if ctype != 5:
                raise ValueError(f"{path}: {name}: compression {ctype} not supported (GZIP only)")
        t = _TYPES[dtype]
        item = np.dtype(endian + t).itemsize * (num_elems if t == "S1" else 1)
        per_record = int(np.prod(dims)) if dims else 1
        rec_bytes = item * per_record * (1 if t == "S1" else num_elems)
        nrec = maxrec + 1
        raw = bytearray(rec_bytes * nrec)
        vxr = vxr_head
        while vxr:
            vnext, nent, nused = _be(buf, vxr + 12, "qii")
            firsts = _be(buf, vxr + 28, "i" * nent)
            lasts = _be(buf, vxr + 28 + 4 * nent, "i" * nent)
            offs = _be(buf, vxr + 28 + 8 * nent, "q" * nent)
            for i in range(nused):
                rsize, rtype = _be(buf, offs[i], "qi")
                n = (lasts[i] - firsts[i] + 1) * rec_bytes
                if rtype == 7:  # VVR
                    chunk = buf[offs[i] + 12:offs[i] + 12 + n]
                elif rtype == 13:  # CVVR
                    csize = _be(buf, offs[i] + 16, "q")[0]
                    chunk = gzip.decompress(buf[offs[i] + 24:offs[i] + 24 + csize])
                else:
                    raise ValueError(f"{path}: {name}: record type {rtype} in a VXR not supported")
                if len(chunk) != n:
                    raise ValueError(f"{path}: {name}: records {firsts[i]}-{lasts[i]}: {len(chunk)} octets, not {n}")
                raw[firsts[i] * rec_bytes:firsts[i] * rec_bytes + n] = chunk
            vxr = vnext
        if t == "S1":
            arr = np.frombuffer(bytes(raw), dtype=f"S{num_elems}").reshape([nrec] + dims)
        else:
            arr = np.frombuffer(bytes(raw), dtype=endian + t).reshape([nrec] + dims + ([num_elems] if num_elems > 1 else []))
        v = Variable(name, dtype, arr if vflags & 1 else arr[0] if nrec else arr, {}, bool(vflags & 1))
        cdf.variables[name] = v
        vars_by_num.append(v)
        off = nxt
    off = adr
    for _ in range(numattr):
        (nxt, agr, scope, _num, ngr, _maxgr, _a, az, nz, _maxz) = _be(buf, off + 12, "qqiiiiiqii")
        name = buf[off + 68:off + 324].split(b"\0", 1)[0].decode()
        for head, count in ((agr, ngr), (az, nz)):
            e = head
            for _ in range(count):
                enext, _anum, dtype, num, num_elems = _be(buf, e + 12, "qiiii")
                v = value(dtype, num_elems, e + 56)
                if not isinstance(v, str) and len(v) == 1:
                    v = v[0]
                if scope in (1, 3):
                    cdf.attrs[name] = v
                else:
                    vars_by_num[num].attrs[name] = v
                e = enext
        off = nxt
    return cdf


# Unix times of the UTC midnights at which TAI - UTC grew by one second (from 10 s in 1972 to 37 s
# since 2017-01-01; IERS Bulletin C). A later leap second must be added here.
_LEAPS = np.array([78796800, 94694400, 126230400, 157766400, 189302400, 220924800, 252460800, 283996800,
                   315532800, 362793600, 394329600, 425865600, 489024000, 567993600, 631152000, 662688000,
                   709948800, 741484800, 773020800, 820454400, 867715200, 915148800, 1136073600, 1230768000,
                   1341100800, 1435708800, 1483228800], dtype=np.int64)
_NS = 1_000_000_000


def tt2000_to_datetime64(tt2000):
    """TT2000 ns -> numpy datetime64[ns] UTC in the Unix count (as the netCDF `time` variable):
    an instant inside a leap second (23:59:60.x) becomes 23:59:59.999999999."""
    # X: TAI as nanoseconds since 1970-01-01T00:00:00 UTC + 10 s of 1972 (TT2000 0 is
    # 2000-01-01T11:58:55.816 UTC, when TAI - UTC was 32 s).
    x = np.asarray(tt2000, dtype=np.int64) + np.int64(946727967_816_000_000)
    starts = (_LEAPS + 10 + np.arange(len(_LEAPS))) * _NS   # X at which leap k's second begins
    done = np.searchsorted(starts + _NS, x, side="right")   # leaps completed at x
    utc = x - (10 + done) * _NS
    nxt = np.clip(done, 0, len(_LEAPS) - 1)
    inside = (done < len(_LEAPS)) & (x >= starts[nxt])
    utc = np.where(inside, _LEAPS[nxt] * _NS - 1, utc)
    return utc.astype("datetime64[ns]")


def main(argv):
    cdf = read(argv[1])
    for k, v in cdf.attrs.items():
        print(f"global {k}: {v}")
    for name, v in cdf.variables.items():
        print(f"variable {name}: type {v.data_type} shape {v.values.shape}")
        for k, a in v.attrs.items():
            print(f"  {k}: {a}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
