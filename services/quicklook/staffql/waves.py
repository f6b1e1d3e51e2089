"""The wave-polarisation quicklook (paper Fig. 16): dynamic spectrum of the magnetic PSD trace,
ellipticity with the sense of polarisation, theta_kB and the azimuth phi, per time-frequency cell
of the SVD analysis (Santolik et al. 2003; docs/science-monitors.md). Cells come from the live
staff.sc{N}.waves topic (WaveCells.on_waves) or from a batch file of `staff monitors` (the netCDF of
--out, or the CSV of --waves-csv: read_batch). Uses the Agg canvas directly (no pyplot state)."""

from __future__ import annotations

import collections
import csv
import dataclasses
import json

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from . import tt2000  # noqa: E402
from .render import save_png  # noqa: E402

PANEL_NAMES = ("waves_dynamic_spectrum", "waves_ellipticity", "waves_theta_kb", "waves_phi")
SENSE_RIGHT, SENSE_LEFT = 1, 2  # staff.v1.PolarisationSense


@dataclasses.dataclass
class Cell:
    """One analysed time-frequency cell: every bin's PSD trace; the SVD parameters at the analysed
    bins (NaN elsewhere). Ellipticity is signed: + right-handed, - left-handed about B0."""
    start_ns: int
    end_ns: int
    bin_hz: float
    psd: np.ndarray          # (bins,) nT^2/Hz, bin k at k * bin_hz
    ellipticity: np.ndarray  # (bins,)
    theta_kb: np.ndarray     # (bins,) deg, [0, 90]
    phi: np.ndarray          # (bins,) deg, (-180, 180]
    planarity: np.ndarray    # (bins,)


class WaveCells:
    """Stores the cells of a rolling window of `window_s` seconds of data time (ending at the newest
    cell), one frequency grid (cells of another bin width replace the older ones, counted)."""

    def __init__(self, window_s: float = float("inf")):
        self.window_ns = window_s * 1e9
        self.cells: collections.deque[Cell] = collections.deque()
        self.grid_changes = 0
        self.messages = 0

    def add(self, cell: Cell):
        if self.cells and (cell.bin_hz != self.cells[-1].bin_hz or len(cell.psd) != len(self.cells[-1].psd)):
            self.cells.clear()
            self.grid_changes += 1
        self.cells.append(cell)
        newest = max(c.end_ns for c in self.cells)
        while self.cells and self.cells[0].end_ns < newest - self.window_ns:
            self.cells.popleft()

    def on_waves(self, msg):
        """One staff.v1.WavePolarisation message."""
        self.messages += 1
        n = len(msg.psd_trace_nt2_per_hz)
        cell = Cell(msg.start_tt2000_ns, msg.end_tt2000_ns, msg.bin_hz,
                    np.asarray(msg.psd_trace_nt2_per_hz, dtype=float),
                    np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan))
        for i, k in enumerate(msg.bin):
            if k >= n:
                continue
            e = abs(msg.ellipticity[i])
            cell.ellipticity[k] = -e if msg.sense[i] == SENSE_LEFT else e
            cell.theta_kb[k] = msg.theta_kb_deg[i]
            cell.phi[k] = msg.phi_deg[i]
            cell.planarity[k] = msg.planarity[i]
        self.add(cell)

    def grid(self):
        """(time edges as TT2000 ns, frequency edges Hz, {name: 2-D array (bins, columns)}), with a
        NaN column over every gap between cells, or None without cells."""
        if not self.cells:
            return None
        cells = sorted(self.cells, key=lambda c: c.start_ns)
        nb = len(cells[0].psd)
        edges, cols = [cells[0].start_ns], []
        blank = np.full(nb, np.nan)
        for i, c in enumerate(cells):
            if i > 0 and c.start_ns > edges[-1]:
                cols.append(None)  # a gap
                edges.append(c.start_ns)
            cols.append(c)
            edges.append(max(c.end_ns, edges[-1] + 1))
        out = {}
        for name in ("psd", "ellipticity", "theta_kb", "phi", "planarity"):
            out[name] = np.column_stack([blank if c is None else getattr(c, name) for c in cols])
        f_edges = (np.arange(nb + 1) - 0.5) * cells[0].bin_hz
        return np.asarray(edges, dtype=np.int64), f_edges, out


def read_batch(path: str, window_s: float = float("inf")) -> WaveCells:
    """The cells of a `staff monitors` output: the netCDF of --out (cell_start, cell_end, every
    bin's psd_trace and the parameters) or the CSV of --waves-csv (analysed bins only: the dynamic spectrum
    then shows those bins)."""
    w = WaveCells(window_s)
    if path.endswith(".nc"):
        import netCDF4  # python3-netcdf4
        with netCDF4.Dataset(path) as g:
            start = np.asarray(g["cell_start"][:], dtype=np.int64)
            end = np.asarray(g["cell_end"][:], dtype=np.int64)
            bin_hz = float(g["frequency"][1] - g["frequency"][0])
            arrays = {k: np.ma.filled(g[k][:].astype(float), np.nan)
                      for k in ("psd_trace", "ellipticity", "theta_kb", "phi", "planarity")}
            sense = np.ma.filled(g["sense"][:].astype(int), 0)
            for i in range(len(start)):
                e = np.abs(arrays["ellipticity"][i])
                e = np.where(sense[i] == SENSE_LEFT, -e, e)
                w.add(Cell(int(start[i]), int(end[i]), bin_hz, arrays["psd_trace"][i], e,
                           arrays["theta_kb"][i], arrays["phi"][i], arrays["planarity"][i]))
        return w
    rows = collections.defaultdict(list)
    freqs = set()
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            rows[(int(r["start_tt2000_ns"]), int(r["end_tt2000_ns"]))].append(r)
            freqs.add(float(r["frequency_hz"]))
    if not rows:
        return w
    # The CSV holds the analysed bins only: the bin width is the largest one every frequency is a
    # multiple of (the netCDF carries the grid itself).
    fs = sorted(freqs)
    bin_hz = min([fs[0]] + list(np.diff(fs)))
    for n in range(1, 65):
        b = bin_hz / n
        if all(abs(f / b - round(f / b)) < 1e-6 for f in fs):
            bin_hz = b
            break
    nb = int(round(max(fs) / bin_hz)) + 1
    for (start, end), rs in sorted(rows.items()):
        c = Cell(start, end, bin_hz, *(np.full(nb, np.nan) for _ in range(5)))
        for r in rs:
            k = int(round(float(r["frequency_hz"]) / bin_hz))
            e = abs(float(r["ellipticity"]))
            c.psd[k] = float(r["psd_trace_nt2_per_hz"])
            c.ellipticity[k] = -e if r["sense"] == "left" else e
            c.theta_kb[k] = float(r["theta_kb_deg"])
            c.phi[k] = float(r["phi_deg"])
            c.planarity[k] = float(r["planarity"])
        w.add(c)
    return w


def render(cells: WaveCells, out_path: str, title: str, context: dict | None = None) -> dict:
    """Draws the four panels and writes out_path atomically. Returns the metadata written into the
    PNG (key staff.waves): cells, bins analysed, and the median ellipticity, theta_kB and phi over
    the analysed bins."""
    fig = Figure(figsize=(14.0, 11.0), dpi=80)
    FigureCanvasAgg(fig)
    axes = fig.subplots(4, 1, sharex=True, gridspec_kw={"hspace": 0.08, "left": 0.07, "right": 0.93,
                                                        "top": 0.95, "bottom": 0.06})
    g = cells.grid()
    meta = {"panels": list(PANEL_NAMES), "cells": len(cells.cells), "grid_changes": cells.grid_changes,
            "bins_analysed": 0, "median": {}}
    specs = (("psd", "PSD trace [nT$^2$/Hz]", "viridis", None),
             ("ellipticity", "ellipticity (+ right, - left)", "RdBu_r", (-1.0, 1.0)),
             ("theta_kb", r"$\theta_{kB}$ [deg]", "viridis", (0.0, 90.0)),
             ("phi", r"$\phi$ [deg] (0: Sun)", "twilight", (-180.0, 180.0)))
    if g is None:
        for ax in axes:
            ax.text(0.5, 0.5, "no waves cells", transform=ax.transAxes, ha="center", va="center")
    else:
        t_edges, f_edges, data = g
        dates = tt2000.to_datetime64(t_edges)
        analysed = np.isfinite(data["ellipticity"])
        meta["bins_analysed"] = int(analysed.sum())
        for name in ("ellipticity", "theta_kb", "phi", "planarity"):
            v = data[name][analysed]
            meta["median"][name] = float(np.median(v)) if len(v) else None
        meta["time_range_utc"] = [tt2000.iso_utc(int(t_edges[0])), tt2000.iso_utc(int(t_edges[-1]))]
        for ax, (name, label, cmap, lim) in zip(axes, specs):
            z = np.ma.masked_invalid(data[name])
            if name == "psd":
                pos = data["psd"][np.isfinite(data["psd"]) & (data["psd"] > 0)]
                norm = LogNorm(vmin=max(pos.min(), pos.max() * 1e-8), vmax=pos.max()) if len(pos) else None
                z = np.ma.masked_where(~(data["psd"] > 0), data["psd"])
                mesh = ax.pcolormesh(dates, f_edges, z, cmap=cmap, norm=norm, shading="flat")
            else:
                mesh = ax.pcolormesh(dates, f_edges, z, cmap=cmap, vmin=lim[0], vmax=lim[1], shading="flat")
            fig.colorbar(mesh, ax=ax, pad=0.01, label=label)
            ax.set_ylabel("f [Hz]")
            ax.set_ylim(f_edges[1], f_edges[-1])
    fig.suptitle(title)
    png_meta = {"Title": title, "Software": "staff_quicklook (services/quicklook, staffql/waves.py)",
                "Description": "Fig. 16 panels: dynamic spectrum, ellipticity, theta_kB, phi; "
                               "docs/science-monitors.md",
                "staff.waves": json.dumps({**meta, **(context or {})}, sort_keys=True)}
    save_png(fig, out_path, png_meta, prefix=".waves-")
    return meta
