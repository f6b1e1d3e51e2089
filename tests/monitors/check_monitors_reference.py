#!/usr/bin/python3
"""Independent references for the science monitors, run by ctest (Debian's /usr/bin/python3, numpy).

1. The SVD wave analysis, written from Santolik, Parrot and Lefeuvre (2003), Radio Sci. 38(1), 1010,
   not from the C++: for each spectral matrix S that `staff_monitors_reference svd` wrote,
     - A = [Re S; Im S] (6 x 3, their Eq. 8-9), numpy's SVD A = U W V^T;
     - planarity F = 1 - sqrt(w3 / w1) (Eq. 12), ellipse axis ratio w2 / w1;
     - the sense from the field-aligned frame, as PRASSADCO-style codes do: with e3 = B0/|B0|,
       e1 = the Sun direction projected normal to e3, e2 = e3 x e1, the spectral matrix rotated into
       (e1, e2, e3), S' = R S R^T; right-handed about B0 when Im S'_12 > 0 (the field turns from e1
       to e2), left-handed when < 0; the ellipticity is +- w2/w1 accordingly;
     - k = the right singular vector of w3, rotated into the same frame, k' = R k, its sign chosen
       with k'_3 >= 0; theta_kB = arccos(k'_3), phi = atan2(k'_2, k'_1) (0 toward the Sun's
       projection, paper Fig. 16); without a Sun direction e1 is any normal, phi is not compared.
   Compared with the C++ to 1e-6 (angles in degrees); k, theta and phi only where the direction is
   defined well enough for two SVD codes to agree to that: (w2 - w3) / w1 > 1e-3 (a linear wave has
   w2 = w3 and any k normal to the field).
2. The sensitivity curve: the quicklook's staffql.sensitivity (Python) and the C++ SensitivityCurve
   read the same table the same way (one source of truth): equal to 1e-12 relative.
"""

import argparse
import os
import subprocess
import sys

import numpy as np

TOL = 1e-6


def field_aligned_frame(b0, sun):
    e3 = b0 / np.linalg.norm(b0)
    ref = sun if sun is not None and np.all(np.isfinite(sun)) else np.array([1.0, 0.0, 0.0])
    e1 = ref - np.dot(ref, e3) * e3
    if np.linalg.norm(e1) < 1e-9:
        e1 = np.array([0.0, 1.0, 0.0]) - e3[1] * e3
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(e3, e1)
    return np.vstack([e1, e2, e3])  # rows: the frame's axes in SR2


def reference(s, b0, sun):
    a = np.vstack([s.real, s.imag])
    _, w, vt = np.linalg.svd(a)
    planarity = 1.0 - np.sqrt(max(w[2], 0.0) / w[0])
    ratio = w[1] / w[0]
    r = field_aligned_frame(b0, sun)
    sp = r @ s @ r.T
    im12 = sp[0, 1].imag
    sense = 1 if im12 > 1e-12 * np.trace(s).real else (-1 if im12 < -1e-12 * np.trace(s).real else 0)
    ellipticity = -ratio if sense < 0 else ratio
    k = r @ vt[2]
    k /= np.linalg.norm(k)
    if k[2] < 0:
        k = -k
    theta = np.degrees(np.arctan2(np.hypot(k[0], k[1]), k[2]))  # arccos(k3), without its loss near 0
    phi = np.degrees(np.arctan2(k[1], k[0]))
    if phi <= -180.0:
        phi += 360.0
    gap = (w[1] - w[2]) / w[0]
    return planarity, ellipticity, sense, theta, phi, w, gap


def check_svd(path):
    rows = np.loadtxt(path, comments="#")
    failures, compared_k = [], 0
    worst = {"planarity": 0.0, "ellipticity": 0.0, "theta": 0.0, "phi": 0.0, "w": 0.0}
    for n, row in enumerate(rows):
        s = (row[0:18:2] + 1j * row[1:18:2]).reshape(3, 3)
        b0, sun = row[18:21], row[21:24]
        cpp = dict(planarity=row[24], ellipticity=row[25], sense=int(row[26]), k=row[27:30], theta=row[30],
                   phi=row[31], w=row[32:35])
        planarity, ellipticity, sense, theta, phi, w, gap = reference(s, b0, sun)
        d = {"planarity": abs(planarity - cpp["planarity"]), "ellipticity": abs(ellipticity - cpp["ellipticity"]),
             "w": float(np.max(np.abs(w - cpp["w"])) / w[0])}
        if sense != cpp["sense"]:
            failures.append(f"case {n}: sense {sense} (reference) against {cpp['sense']}")
        if gap > 1e-3:
            compared_k += 1
            d["theta"] = abs(theta - cpp["theta"])
            if np.all(np.isfinite(sun)):
                d["phi"] = abs((phi - cpp["phi"] + 180.0) % 360.0 - 180.0)
            elif np.isfinite(cpp["phi"]):
                failures.append(f"case {n}: phi {cpp['phi']} without a Sun direction")
        for key, v in d.items():
            worst[key] = max(worst[key], v)
            if not v <= TOL:
                failures.append(f"case {n}: {key} differs by {v:.3e}")
    print(f"SVD: {len(rows)} spectral matrices, k/theta/phi compared on {compared_k}; worst differences: "
          + ", ".join(f"{k} {v:.2e}" for k, v in worst.items()))
    if len(rows) < 500 or compared_k < 400:
        failures.append(f"too few cases compared ({len(rows)}, {compared_k})")
    return failures


def check_sensitivity(path, source_dir):
    sys.path.insert(0, os.path.join(source_dir, "services", "quicklook"))
    from staffql import sensitivity  # noqa: E402
    rows = np.loadtxt(path, comments="#")
    failures, worst = [], 0.0
    for col, name in ((1, "sensor"), (2, "nbr"), (3, "hbr")):
        py = sensitivity.psd_nt2_per_hz(rows[:, 0], name)
        rel = np.max(np.abs(py / rows[:, col] - 1.0))
        worst = max(worst, rel)
        if not rel <= 1e-12:
            failures.append(f"sensitivity column {name}: Python and C++ differ by {rel:.3e}")
    print(f"sensitivity: {len(rows)} frequencies, Python (quicklook) against C++ (monitors): worst {worst:.2e}")
    return failures


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--tool", required=True, help="staff_monitors_reference")
    ap.add_argument("--workdir", required=True)
    ap.add_argument("--source-dir", required=True)
    args = ap.parse_args()
    os.makedirs(args.workdir, exist_ok=True)
    svd = os.path.join(args.workdir, "svd_cases.txt")
    sens = os.path.join(args.workdir, "sensitivity.txt")
    table = os.path.join(args.source_dir, "config", "sensitivity", "staff-sc-sensitivity.csv")
    subprocess.run([args.tool, "svd", svd], check=True)
    subprocess.run([args.tool, "sensitivity", table, sens], check=True)
    failures = check_svd(svd) + check_sensitivity(sens, args.source_dir)
    for f in failures[:20]:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
