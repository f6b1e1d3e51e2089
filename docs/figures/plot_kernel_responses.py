#!/usr/bin/python3
"""The presets' kernel responses against 1/alpha (docs/calibration.md 9), from `staff tf-response`.

    /usr/bin/python3 docs/figures/plot_kernel_responses.py [--staff build/services/staff] \\
        [--config config/staffd.textproto] [--sc 2] [--out docs/figures/kernel_responses.png]

Runs `staff tf-response` for the caa, themis and staff presets at NBR and HBR (spacecraft --sc,
the configuration's tables) and draws, per rate, the worst of the three SCS axes of the gain error
|G alpha| - 1 (%) and of the phase error arg(G alpha) (deg), with the staff acceptance bounds.
Needs Debian's python3-matplotlib.
"""
import argparse
import os
import subprocess

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def response(staff, config, sc, rate, preset):
    out = subprocess.run([staff, "tf-response", "--config", config, "--sc", str(sc), "--rate", rate,
                          "--preset", preset, "--points-per-decade", "60"],
                         check=True, capture_output=True, text=True).stdout
    f, gain, phase = [], [], []
    for line in out.splitlines():
        if not line or line.startswith("#") or line.startswith("frequency_hz"):
            continue
        v = [float(x) for x in line.split(",")]
        f.append(v[0])
        gain.append(max(abs(v[1]), abs(v[3]), abs(v[5])))
        phase.append(max(abs(v[2]), abs(v[4]), abs(v[6])))
    return f, gain, phase


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--staff", default=os.path.join(ROOT, "build/services/staff"))
    p.add_argument("--config", default=os.path.join(ROOT, "config/staffd.textproto"))
    p.add_argument("--sc", type=int, default=2)
    p.add_argument("--out", default=os.path.join(ROOT, "docs/figures/kernel_responses.png"))
    a = p.parse_args()
    fig, axes = plt.subplots(2, 2, figsize=(12, 7.5), sharex="col")
    colours = {"caa": "tab:blue", "themis": "tab:orange", "staff": "tab:green"}
    for col, (rate, fs, band, edge) in enumerate((("nbr", 25.0, (0.3, 10.0), 0.2), ("hbr", 450.0, (1.0, 202.5), 0.5))):
        for preset in ("caa", "themis", "staff"):
            f, gain, phase = response(a.staff, a.config, a.sc, rate, preset)
            axes[0, col].loglog(f, [max(g, 1e-4) for g in gain], color=colours[preset], label=preset)
            axes[1, col].loglog(f, [max(x, 1e-4) for x in phase], color=colours[preset], label=preset)
        for row, (tight, loose, unit) in enumerate(((0.1, 0.5, "%"), (0.1, 0.5, "deg"))):
            ax = axes[row, col]
            ax.hlines(tight, band[0], band[1], colors="k", linestyles="--", lw=1)
            ax.plot([edge], [loose], "kv")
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


if __name__ == "__main__":
    main()
