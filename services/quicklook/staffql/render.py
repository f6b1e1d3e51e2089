"""The quicklook PNG: seven panels (SR2 Bx, By, Bz; B_perp; phase; dynamic spectrum; averaged PSD
with the sensitivity curve), a summary text and PNG text chunks with what was drawn. Uses the Agg
canvas directly (no pyplot state), so it is safe in a long-running process."""

from __future__ import annotations

import json
import os
import tempfile
import textwrap

import matplotlib

matplotlib.use("Agg")
import matplotlib.dates as mdates  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.transforms import blended_transform_factory  # noqa: E402

from . import quality, sensitivity, tt2000  # noqa: E402
from .stream import RATE_NAMES, StreamMonitor  # noqa: E402

PANEL_NAMES = ("wf_sr2_bx", "wf_sr2_by", "wf_sr2_bz", "dc_b_perp", "dc_phase", "dynamic_spectrum",
               "psd_average")
COMPONENT_COLOURS = ("tab:blue", "tab:orange", "tab:green")
MARK_STYLES = {  # kind -> (colour, line style, legend text)
    "index_gap": ("red", "--", "sample-index jump (not received)"),
    "sequence_gap": ("red", ":", "sequence gap (messages missed)"),
    "time_gap": ("darkorange", "-.", "time gap in the data"),
    "rate_change": ("purple", "-", "rate change"),
    "run_change": ("black", "-", "run_id change (daemon restart)"),
}
MAX_MARKS = 200            # vertical lines drawn per panel at most (all are counted)
MAX_POINTS_PER_PANEL = 20000  # waveform points drawn per component; beyond, a min/max envelope
WIDTH_IN, HEIGHT_IN, DPI = 16.0, 13.0, 80


def _envelope(x, y, nbins):
    """Min/max per bin (2 points per bin; a bin of NaN only stays NaN, a break) so a long window
    draws fast and still shows every peak."""
    n = len(x)
    if n <= 2 * nbins:
        return x, y
    starts = np.linspace(0, n, nbins + 1).astype(int)[:-1]
    ends = np.append(starts[1:], n) - 1
    xo = np.empty(2 * nbins, dtype=x.dtype)
    yo = np.empty(2 * nbins)
    xo[0::2], xo[1::2] = x[starts], x[ends]
    with np.errstate(invalid="ignore"):
        yo[0::2] = np.fmin.reduceat(y, starts)   # fmin/fmax skip NaN unless all are NaN
        yo[1::2] = np.fmax.reduceat(y, starts)
    return xo, yo


def _runs(mask):
    """(start, stop) index pairs of the True runs of a boolean array."""
    if not mask.any():
        return []
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)))


def _spans(ax, t, mask, colour, height, alpha):
    """Shade the time spans where mask is True, along the bottom `height` of the panel."""
    runs = _runs(mask)
    if not runs:
        return 0
    dates = mdates.date2num(tt2000.to_datetime64(t))
    xr = [(dates[a], max(dates[b - 1] - dates[a], 1e-9)) for a, b in runs[:2000]]
    ax.broken_barh(xr, (0, height), transform=blended_transform_factory(ax.transData, ax.transAxes),
                   facecolors=colour, alpha=alpha, linewidth=0)
    return len(runs)


def _marks(ax, monitor: StreamMonitor, kinds_drawn: set):
    for m in list(monitor.marks)[-MAX_MARKS:]:
        colour, style, _ = MARK_STYLES[m.kind]
        ax.axvline(tt2000.to_datetime64(m.tt2000_ns), color=colour, linestyle=style, linewidth=1.0, alpha=0.8)
        kinds_drawn.add(m.kind)


def _no_data(ax, what):
    ax.text(0.5, 0.5, f"no {what} received in the window", transform=ax.transAxes, ha="center",
            va="center", color="0.4")


def render(monitor: StreamMonitor, out_path: str, context: dict) -> dict:
    """Draws the panels and writes out_path atomically (a temporary file in the same directory,
    then rename). Returns the metadata written into the PNG (also the caller's summary)."""
    fig = Figure(figsize=(WIDTH_IN, HEIGHT_IN), dpi=DPI)
    FigureCanvasAgg(fig)
    gs = fig.add_gridspec(6, 2, width_ratios=(2.1, 1.0), height_ratios=(1, 1, 1, 0.8, 0.8, 1.3),
                          left=0.06, right=0.98, top=0.94, bottom=0.05, hspace=0.12, wspace=0.16)
    axes = [fig.add_subplot(gs[0, 0])]
    for r in range(1, 6):
        axes.append(fig.add_subplot(gs[r, 0], sharex=axes[0]))
    ax_psd = fig.add_subplot(gs[0:3, 1])
    axes.append(ax_psd)
    points = {}
    kinds_drawn: set = set()

    # SR2 waveform, one panel per component.
    t, b, q, brk = monitor.waveform()
    grey = (q & quality.MASK_GREY) != 0
    caution = ((q & quality.MASK_CAUTION) != 0) & ~grey
    dates = tt2000.to_datetime64(t) if len(t) else None
    for k, (ax, name) in enumerate(zip(axes[:3], ("Bx", "By", "Bz"))):
        finite = np.isfinite(b[:, k]) if len(t) else np.zeros(0, bool)
        points[PANEL_NAMES[k]] = int(finite.sum())
        if len(t):
            nb = MAX_POINTS_PER_PANEL // 2
            xs, ys = _envelope(dates, b[:, k], nb)
            ax.plot(xs, ys, color="0.65", linewidth=0.7)  # every finite sample, grey underneath
            good = np.where(grey, np.nan, b[:, k])
            xs, ys = _envelope(dates, good, nb)
            ax.plot(xs, ys, color=COMPONENT_COLOURS[k], linewidth=0.8)
            _spans(ax, t, grey, "0.5", 1.0, 0.12)
            _spans(ax, t, caution, "darkorange", 0.06, 0.9)
            _spans(ax, t, ~finite & ~brk, "red", 0.03, 0.9)  # NaN samples (not the inserted breaks)
            _marks(ax, monitor, kinds_drawn)
        else:
            _no_data(ax, "SR2 waveform")
        ax.set_ylabel(f"{name} SR2 [nT]")
        ax.grid(True, alpha=0.3)

    # DC field: B_perp and phase.
    dc = monitor.dc_arrays()
    ax_bp, ax_ph = axes[3], axes[4]
    points["dc_b_perp"] = int(np.isfinite(dc["b_perp"]).sum())
    points["dc_phase"] = int(np.isfinite(dc["phase"]).sum())
    if len(dc["t"]):
        d = tt2000.to_datetime64(dc["t"])
        bad = dc["q"] != 0
        for ax, key in ((ax_bp, "b_perp"), (ax_ph, "phase")):
            ax.plot(d[~bad], dc[key][~bad], ".", color="tab:red", markersize=3)
            ax.plot(d[bad], dc[key][bad], ".", color="0.6", markersize=3)
            _marks(ax, monitor, kinds_drawn)
        spin = dc["spin"][np.isfinite(dc["spin"])]
        if len(spin):
            ax_bp.text(0.01, 0.92, f"spin period {spin[-1]:.4f} s", transform=ax_bp.transAxes, va="top",
                       fontsize=9)
    else:
        _no_data(ax_bp, "DC field")
        _no_data(ax_ph, "DC field")
    ax_bp.set_ylabel("B_perp [nT]")
    ax_ph.set_ylabel("phase [deg]")
    ax_ph.set_ylim(-180, 180)
    ax_ph.set_yticks([-180, -90, 0, 90, 180])
    for ax in (ax_bp, ax_ph):
        ax.grid(True, alpha=0.3)

    # Dynamic spectrum: trace of the PSD (x + y + z), one column per spectrum.
    ax_ds = axes[5]
    spectra = list(monitor.spectra)
    points["dynamic_spectrum"] = len(spectra)
    mesh = None
    if spectra:
        traces = [np.sum(s["psd"], axis=1) for s in spectra]
        pos = np.concatenate([tr[np.isfinite(tr) & (tr > 0)] for tr in traces] or [np.zeros(0)])
        vmin, vmax = (np.log10(np.percentile(pos, [2, 99.5])) if len(pos) else (-8.0, 0.0))
        if vmax <= vmin:
            vmax = vmin + 1.0
        fmin = min(s["f"][s["f"] > 0].min() for s in spectra if (s["f"] > 0).any())
        fmax = max(s["f"].max() for s in spectra)
        for i, (s, tr) in enumerate(zip(spectra, traces)):
            f = s["f"]
            fe = np.concatenate([[max(f[0], fmin / 2)], (f[1:] + f[:-1]) / 2, [f[-1]]])
            # A column spans the spectrum's interval, cut where the next one starts (intervals may
            # overlap): each time shows the newest spectrum that began before it.
            t1 = s["t1"] if i + 1 == len(spectra) else min(s["t1"], max(spectra[i + 1]["t0"], s["t0"] + 1))
            te = tt2000.to_datetime64(np.array([s["t0"], t1]))
            with np.errstate(divide="ignore", invalid="ignore"):
                z = np.log10(np.where(tr > 0, tr, np.nan))
            mesh = ax_ds.pcolormesh(mdates.date2num(te), fe, np.ma.masked_invalid(z)[:, None],
                                    shading="flat", cmap="viridis", vmin=vmin, vmax=vmax)
        ax_ds.set_yscale("log")
        ax_ds.set_ylim(fmin / 2, fmax)
        _marks(ax_ds, monitor, kinds_drawn)
    else:
        _no_data(ax_ds, "spectra")
    ax_ds.set_ylabel("frequency [Hz]")
    ax_ds.set_xlabel("UTC")
    if mesh is not None:
        # In an inset outside the panel, so that the panel keeps the width (time scale) of the
        # panels above it.
        cb = fig.colorbar(mesh, cax=ax_ds.inset_axes([1.01, 0.0, 0.015, 1.0]))
        cb.set_label("log10 PSD trace [nT²/Hz]")
    for ax in axes[:5]:
        ax.tick_params(labelbottom=False)
    ax_ds.xaxis.set_major_formatter(mdates.DateFormatter("%H:%M:%S"))

    # Averaged PSD with the sensitivity curve.
    avg = monitor.averaged_psd()
    points["psd_average"] = 0
    if avg is not None:
        f, psd, count, rate = avg
        keep = f > 0
        for k, name in enumerate(("x", "y", "z")):
            ax_psd.loglog(f[keep], psd[keep, k], color=COMPONENT_COLOURS[k], linewidth=1.0, label=f"B{name} SR2")
        fs = np.logspace(np.log10(f[keep].min()), np.log10(f.max()), 200)
        ax_psd.loglog(fs, sensitivity.psd_nt2_per_hz(fs), color="green", linestyle="--", linewidth=1.2,
                      label="ground sensitivity (approx.)")
        points["psd_average"] = int(keep.sum())
        ax_psd.set_title(f"PSD, mean of {count} spectra ({RATE_NAMES.get(rate, '?')})", fontsize=10)
        ax_psd.legend(fontsize=8, loc="lower left")
    else:
        _no_data(ax_psd, "spectra")
        ax_psd.set_title("PSD", fontsize=10)
    ax_psd.set_xlabel("frequency [Hz]")
    ax_psd.set_ylabel("PSD [nT²/Hz]")
    ax_psd.grid(True, which="both", alpha=0.3)
    ax_psd.text(0.0, -0.11, "sensitivity: " + textwrap.fill(sensitivity.SOURCE, 70), transform=ax_psd.transAxes,
                fontsize=7.5, va="top")

    summary = monitor.summary()
    t_lo = summary_time(monitor)
    title = (f"STAFF-SC quicklook  SC{monitor.spacecraft}  {context.get('endpoint', '')}  "
             f"window {context.get('window_s', 0):g} s  {t_lo[0] or '-'} .. {t_lo[1] or '-'}")
    fig.suptitle(title, fontsize=12)
    _summary_text(fig, monitor, summary, kinds_drawn)

    fig.canvas.draw()
    height_px = fig.bbox.height
    boxes = {}
    for name, ax in zip(PANEL_NAMES, axes):
        bb = ax.get_window_extent()
        boxes[name] = [int(bb.x0), int(height_px - bb.y1), int(bb.x1), int(height_px - bb.y0)]

    meta = {
        "panels": len(PANEL_NAMES),
        "panel_names": list(PANEL_NAMES),
        "panel_points": points,
        "panel_boxes_px": boxes,
        "time_range_utc": list(t_lo),
        "time_range_tt2000_ns": [monitor.first_ns, monitor.latest_ns],
        "window_s": context.get("window_s"),
        "endpoint": context.get("endpoint"),
        "collected_s": context.get("collected_s"),
        "sensitivity": sensitivity.SOURCE,
        **summary,
    }
    png_meta = {
        "Title": f"STAFF-SC quicklook SC{monitor.spacecraft}",
        "Software": "staff_quicklook (services/quicklook)",
        "Description": "SR2 waveform, B_perp, phase, dynamic spectrum, averaged PSD; docs/quicklook.md",
        "Source": str(context.get("endpoint", "")),
        "staff.panels": str(len(PANEL_NAMES)),
        "staff.spacecraft": str(monitor.spacecraft),
        "staff.messages_per_topic": json.dumps(summary["messages_per_topic"], sort_keys=True),
        "staff.time_range_utc": f"{t_lo[0] or ''}/{t_lo[1] or ''}",
        "staff.quicklook": json.dumps(meta, sort_keys=True),
    }
    save_png(fig, out_path, png_meta)
    return meta


def save_png(fig, out_path: str, png_meta: dict, prefix: str = ".quicklook-"):
    """Writes the figure to out_path atomically: a temporary file in the same directory, then
    rename, readable by others."""
    out_dir = os.path.dirname(os.path.abspath(out_path))
    fd, tmp = tempfile.mkstemp(prefix=prefix, suffix=".png", dir=out_dir)
    umask = os.umask(0)
    os.umask(umask)
    os.fchmod(fd, 0o666 & ~umask)  # mkstemp creates 0600; a quicklook is meant to be read by others
    try:
        with os.fdopen(fd, "wb") as f:
            fig.savefig(f, format="png", metadata=png_meta)
        os.replace(tmp, out_path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def summary_time(monitor: StreamMonitor):
    """(first, last) UTC ISO strings of the data time received (since start), or (None, None)."""
    if monitor.latest_ns is None:
        return (None, None)
    return (tt2000.iso_utc(monitor.first_ns), tt2000.iso_utc(monitor.latest_ns))


def _summary_text(fig, monitor: StreamMonitor, s: dict, kinds_drawn: set):
    st = monitor.last_status
    lines = [
        f"run_id: {', '.join(r[:12] for r in s['run_ids']) or '-'}   (changes: {s['run_changes']})",
        f"calibration_id: {', '.join(c[:12] for c in s['calibration_ids']) or '-'}",
        f"rates: {' -> '.join(s['rates_seen']) or '-'}   rate changes: {s['rate_changes']}   "
        f"segment changes: {s['segment_changes']}",
        "messages (new / repeats):",
    ]
    for topic, n in s["messages_per_topic"].items():
        lines.append(f"  {topic}: {n} / {s['repeats_per_topic'].get(topic, 0)}")
    lines += [
        f"sequence gaps: {s['sequence_gaps']} ({s['missed_messages']} messages missed)",
        f"sample-index jumps: {s['index_discontinuities']} ({s['index_missing_samples']} samples not received)",
        f"time gaps in the data: {s['time_gaps']} ({s['time_gap_samples']} samples)",
        f"daemon events: " + (", ".join(f"{k} {v}" for k, v in s["daemon_events"].items()) or "none"),
        f"samples: {s['samples']}   NaN: {s['nan_samples']}   greyed: {s['grey_samples']}   "
        f"caution: {s['caution_samples']}",
    ]
    if st is not None:
        drops = sum(st.publish_dropped_by_topic.values())
        lines.append(f"status: up {st.uptime_s:.0f} s, messages {st.messages_offered} offered, "
                     f"{st.packets_rejected} rejected, {drops} publish drops, {st.version}")
    lines.append("grey: EDGE, NO_SPIN_FIT, NO_SPIN_MODEL, SLEW_LIMITED, ADC_SATURATED")
    lines.append("orange ticks: caution bits; red ticks: NaN samples")
    for kind in sorted(kinds_drawn):
        colour, style, text = MARK_STYLES[kind]
        lines.append(f"line {style} {colour}: {text}")
    wrapped = [w for line in lines for w in textwrap.wrap(line, 66, subsequent_indent="    ")]
    fig.text(0.695, 0.41, "\n".join(wrapped), fontsize=8, family="monospace", va="top", ha="left")
