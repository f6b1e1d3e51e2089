#!/usr/bin/python3
"""The measurement behind the least-squares design's defaults (docs/calibration.md 9).

    /usr/bin/python3 docs/figures/sweep_design_defaults.py [--staff build/services/staff] [--sc 2]

For each rate, varies one parameter of the staff preset's least_squares design at a time
(pass_band_start_hz, stop_band_weight, transition_weight, grid_density) and prints, from
`staff tf-response`, for the worst SCS axis: the worst gain and phase errors in the acceptance band
(0.3-10 Hz NBR, 1-202.5 Hz HBR), the gain error at its low frequency (0.2 Hz NBR, 0.5 Hz HBR), the
leakage below f_cut relative to the pass band start, the largest |G alpha| between f_cut and the
pass band start, and the noise gain relative to the caa kernel.
"""
import argparse
import os
import re
import subprocess
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FIGURE = re.compile(r"# (\w): pass band worst ([\d.]+) % / ([\d.]+) deg; leakage below f_cut ([\d.]+) % .*"
                    r"f_cut\.\.f_pass ([\d.]+); noise gain .* x([\d.]+)\)")


def measure(staff, sc, rate, ls):
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "staffd.textproto")
        with open(path, "w") as f:
            f.write('transfer_functions { directory: "%s" }\n' % os.path.join(ROOT, "config/transfer-functions"))
            f.write("spacecraft { id: %d }\n" % sc)
            f.write('calibration { preset: "staff" %s { least_squares { %s } } }\n' % (rate, ls))
        edge = 0.2 if rate == "nbr" else 0.5
        band = (0.3, 10.0) if rate == "nbr" else (1.0, 202.5)
        out = subprocess.run([staff, "tf-response", "--config", path, "--sc", str(sc), "--rate", rate,
                              "--points-per-decade", "40"],
                             check=True, capture_output=True, text=True).stdout
    figures = [0.0] * 3  # leakage, transition, noise ratio: worst axis
    for m in FIGURE.finditer(out):
        figures = [max(w, float(v)) for w, v in zip(figures, m.groups()[3:])]
    gain = phase = edgeGain = 0.0
    for line in out.splitlines():
        if line and not line.startswith("#") and not line.startswith("frequency"):
            v = [float(x) for x in line.split(",")]
            if band[0] <= v[0] <= band[1]:
                gain = max(gain, abs(v[1]), abs(v[3]), abs(v[5]))
                phase = max(phase, abs(v[2]), abs(v[4]), abs(v[6]))
            if abs(v[0] - edge) / edge < 0.03:
                edgeGain = max(edgeGain, abs(v[1]), abs(v[3]), abs(v[5]))
    return (gain, phase, edgeGain, *figures)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--staff", default=os.path.join(ROOT, "build/services/staff"))
    p.add_argument("--sc", type=int, default=2)
    a = p.parse_args()
    sweeps = {
        "nbr": [("pass_band_start_hz", [0.15, 0.18, 0.2, 0.25, 0.3]), ("stop_band_weight", [1, 10, 100]),
                ("transition_weight", [1e-4, 1e-3, 1e-2]), ("grid_density", [4, 8, 16])],
        "hbr": [("pass_band_start_hz", [0.4, 0.5, 0.6, 0.8]), ("stop_band_weight", [1, 10, 100]),
                ("transition_weight", [1e-4, 1e-3, 1e-2]), ("grid_density", [4, 8, 16])],
    }
    print("| rate | parameter | value | worst gain % / phase deg, 0.3-10 Hz (NBR), 1-202.5 Hz (HBR) | gain % at 0.2 / 0.5 Hz | leakage % | "
          "max abs(G alpha) transition | noise vs caa |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for rate, params in sweeps.items():
        for name, values in params:
            for v in values:
                g, ph, edge, leak, trans, noise = measure(a.staff, a.sc, rate, "%s: %g" % (name, v))
                print("| %s | %s | %g | %.4f / %.4f | %.3f | %.3f | %.4f | %.3f |" % (rate.upper(), name, v, g, ph, edge,
                                                                                  leak, trans, noise))


if __name__ == "__main__":
    main()
