#!/usr/bin/python3
"""The presets' kernel responses against 1/alpha (docs/calibration.md 9), from `staff tf-response`.

    /usr/bin/python3 docs/figures/plot_kernel_responses.py [--staff build/services/staff] \\
        [--config config/staffd.textproto] [--sc 2] [--out docs/figures/kernel_responses.png] [--table]

Runs `staff tf-response` for the caa, themis and staff presets at NBR and HBR (spacecraft --sc,
the configuration's tables) and draws, per rate, the worst of the three SCS axes of the gain error
|G alpha| - 1 (%) and of the phase error arg(G alpha) (deg), with the staff acceptance bounds.
--table prints instead the comparison table of docs/calibration.md 9 (markdown): per preset and
rate, the worst axis's errors in the acceptance band (0.3-10 Hz NBR, 1-202.5 Hz HBR) and at its
low end (0.2 Hz NBR, 0.5 Hz HBR), at a few frequencies, the leakage below f_cut, the largest
|G alpha| between f_cut and the staff pass band start, and the white-noise gain against caa's.
Needs Debian's python3-matplotlib (not for --table).
"""
import argparse
import os
import re
import subprocess

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
RATES = (("nbr", 25.0, (0.3, 10.0), 0.2, (1.0, 3.0, 6.0, 10.0)),
         ("hbr", 450.0, (1.0, 202.5), 0.5, (1.0, 6.0, 50.0, 180.0)))
FIGURE = re.compile(r"# (\w): pass band worst .*; leakage below f_cut ([\d.]+) % .*f_cut\.\.f_pass ([\d.]+); "
                    r"noise gain .* x([\d.]+)\)")


def response(staff, config, sc, rate, preset, per_decade=60):
    """Rows (f, worst gain error %, worst phase error deg, signed gain of the worst axis) and figures."""
    out = subprocess.run([staff, "tf-response", "--config", config, "--sc", str(sc), "--rate", rate,
                          "--preset", preset, "--points-per-decade", str(per_decade)],
                         check=True, capture_output=True, text=True).stdout
    rows, figures = [], [0.0, 0.0, 0.0]
    for line in out.splitlines():
        m = FIGURE.match(line)
        if m:
            figures = [max(a, float(b)) for a, b in zip(figures, m.groups()[1:])]
        if not line or line.startswith("#") or line.startswith("frequency_hz"):
            continue
        v = [float(x) for x in line.split(",")]
        rows.append((v[0], max(abs(v[1]), abs(v[3]), abs(v[5])), max(abs(v[2]), abs(v[4]), abs(v[6]))))
    return rows, figures


def nearest(rows, f):
    return min(rows, key=lambda r: abs(r[0] - f))


def table(a):
    for rate, fs, band, edge, points in RATES:
        print(f"{rate.upper()} (SC{a.sc} tables, worst of x, y, z; gain error % / phase error deg):\n")
        print(f"| preset | {band[0]:g}-{band[1]:g} Hz worst | at {edge:g} Hz | " +
              " | ".join(f"at {f:g} Hz" for f in points) +
              " | leakage below f_cut | max abs(G alpha), f_cut to f_pass | noise gain vs caa |")
        print("| --- " * (6 + len(points)) + "|")
        for preset in ("caa", "themis", "staff"):
            rows, (leak, trans, noise) = response(a.staff, a.config, a.sc, rate, preset, 200)
            inband = [r for r in rows if band[0] <= r[0] <= band[1]]
            cells = [f"{max(r[1] for r in inband):.3f} / {max(r[2] for r in inband):.3f}"]
            for f in (edge, *points):
                r = nearest(rows, f)
                cells.append(f"{r[1]:.3f} / {r[2]:.3f}")
            print(f"| {preset} | " + " | ".join(cells) + f" | {leak:.2f}% | {trans:.4f} | x{noise:.3f} |")
        print()


def plot(a):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, 2, figsize=(12, 7.5), sharex="col")
    colours = {"caa": "tab:blue", "themis": "tab:orange", "staff": "tab:green"}
    for col, (rate, fs, band, edge, _) in enumerate(RATES):
        for preset in ("caa", "themis", "staff"):
            rows, _ = response(a.staff, a.config, a.sc, rate, preset)
            f = [r[0] for r in rows]
            axes[0, col].loglog(f, [max(r[1], 1e-4) for r in rows], color=colours[preset], label=preset)
            axes[1, col].loglog(f, [max(r[2], 1e-4) for r in rows], color=colours[preset], label=preset)
        for row, unit in enumerate(("%", "deg")):
            ax = axes[row, col]
            ax.hlines(0.1, band[0], band[1], colors="k", linestyles="--", lw=1)
            ax.plot([edge], [0.5], "kv")
            ax.axvline(0.1, color="grey", lw=0.8, ls=":")
            ax.set_ylim(1e-4, 300)
            ax.grid(True, which="both", alpha=0.3)
            ax.set_ylabel(("gain error |G alpha| - 1 (" if row == 0 else "phase error arg(G alpha) (") + unit + ")")
        axes[0, col].set_title(f"{rate.upper()} (fs {fs:g} Hz), SC{a.sc} tables, worst of x, y, z and kept positions")
        axes[1, col].set_xlabel("frequency (Hz); dotted: f_cut; dashed / triangle: the staff acceptance bounds")
        axes[0, col].legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(a.out, dpi=90)
    print("wrote", a.out)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--staff", default=os.path.join(ROOT, "build/services/staff"))
    p.add_argument("--config", default=os.path.join(ROOT, "config/staffd.textproto"))
    p.add_argument("--sc", type=int, default=2)
    p.add_argument("--out", default=os.path.join(ROOT, "docs/figures/kernel_responses.png"))
    p.add_argument("--table", action="store_true", help="print the comparison table instead of the plot")
    a = p.parse_args()
    table(a) if a.table else plot(a)


if __name__ == "__main__":
    main()
