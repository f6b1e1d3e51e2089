"""TT2000 nanoseconds <-> UTC for plot labels and metadata.

TT2000 counts SI nanoseconds since 2000-01-01T12:00:00 TT, i.e. 2000-01-01T11:58:55.816 UTC
(TT - TAI = 32.184 s, TAI - UTC = 32 s then). UTC therefore lags by the leap seconds inserted since
2000; the table below lists them (IERS Bulletin C; none announced after 2016-12-31, checked against
ERFA's eraDat, which the C++ side uses). Times before 2000-01-01 are outside the table and come out
late by the leap seconds of 1999 and before: Cluster data start in 2000, so the quicklook does not
carry them.
"""

import datetime as _dt

import numpy as np

# Unix time (UTC) of TT2000 = 0, in ns: 2000-01-01T11:58:55.816 UTC.
TT2000_EPOCH_UNIX_NS = 946_727_935_816_000_000

# First UTC day after each leap second inserted since 2000 (TAI - UTC steps by +1 s at 00:00:00).
_LEAP_DAYS_UTC = ("2006-01-01", "2009-01-01", "2012-07-01", "2015-07-01", "2017-01-01")


def _unix_ns(day: str) -> int:
    d = _dt.datetime.strptime(day, "%Y-%m-%d").replace(tzinfo=_dt.timezone.utc)
    return int(d.timestamp()) * 1_000_000_000


_LEAP_UNIX_NS = np.array([_unix_ns(d) for d in _LEAP_DAYS_UTC], dtype=np.int64)
# TT2000 of each leap step (the first instant with the new offset) and the offset from then on.
_LEAP_TT2000 = np.array(
    [_unix_ns(d) - TT2000_EPOCH_UNIX_NS + (i + 1) * 1_000_000_000 for i, d in enumerate(_LEAP_DAYS_UTC)],
    dtype=np.int64)


def leap_seconds_since_2000(tt2000_ns):
    """Leap seconds inserted between 2000-01-01 and the given TT2000 time(s)."""
    return np.searchsorted(_LEAP_TT2000, np.asarray(tt2000_ns, dtype=np.int64), side="right")


def to_unix_ns(tt2000_ns):
    """TT2000 ns -> Unix ns (UTC); scalars give a Python int, arrays an int64 array."""
    t = np.asarray(tt2000_ns, dtype=np.int64)
    u = t + TT2000_EPOCH_UNIX_NS - leap_seconds_since_2000(t).astype(np.int64) * 1_000_000_000
    return int(u) if u.ndim == 0 else u


def from_unix_ns(unix_ns: int) -> int:
    """Unix ns (UTC) -> TT2000 ns (a time inside a leap second itself has no Unix value)."""
    leaps = int(np.searchsorted(_LEAP_UNIX_NS, int(unix_ns), side="right"))
    return int(unix_ns) - TT2000_EPOCH_UNIX_NS + leaps * 1_000_000_000


def to_datetime64(tt2000_ns):
    """TT2000 ns -> numpy datetime64[ns] in UTC (what matplotlib's date axes take)."""
    return np.asarray(to_unix_ns(tt2000_ns), dtype=np.int64).astype("datetime64[ns]")


def iso_utc(tt2000_ns, decimals: int = 3) -> str:
    """'2001-08-03T12:00:00.000Z' for a TT2000 time."""
    u = to_unix_ns(int(tt2000_ns))
    s, ns = divmod(u, 1_000_000_000)
    text = _dt.datetime.fromtimestamp(s, tz=_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%S")
    if decimals > 0:
        text += "." + f"{ns:09d}"[:decimals]
    return text + "Z"


def parse_iso_utc(text: str) -> int:
    """'YYYY-MM-DDThh:mm:ss[.fff][Z]' (UTC) -> TT2000 ns."""
    body = text.rstrip("Z")
    whole, _, frac = body.partition(".")
    d = _dt.datetime.strptime(whole, "%Y-%m-%dT%H:%M:%S").replace(tzinfo=_dt.timezone.utc)
    ns = int((frac + "000000000")[:9]) if frac else 0
    return from_unix_ns(int(d.timestamp()) * 1_000_000_000 + ns)
