#!/usr/bin/python3
"""The spin fit's leakage near the spin frequency (docs/calibration.md 9, "The fit span").

    /usr/bin/python3 docs/figures/fit_leakage.py

For a fit weight u (samples at NBR, 25 Hz), the weighted least-squares fit of [1, cos, sin] at the
spin frequency (0.25 Hz) on a unit sinusoid at 0.25 Hz + d: the amplitude of the fitted tone (the
share of the wave the fit takes as spin tone), the worse of two phases. Printed for the Blackman of
the 41 s window (the staff NBR fit window) and for it convolved with the fit span's Kaiser comb
(CalibrationParams::fitSpan: span, step 2 s, beta), as KernelDesign builds it.
"""
import numpy as np
from scipy.special import i0

FS, F_SPIN, NKERN, NSHIFT = 25.0, 0.25, 1024, 2


def leakage(u, d):
    t = (np.arange(len(u)) - (len(u) - 1) / 2) / FS
    b = np.stack([np.ones_like(t), np.cos(2 * np.pi * F_SPIN * t), np.sin(2 * np.pi * F_SPIN * t)], 1)
    ub = b * u[:, None]
    g = np.linalg.inv(ub.T @ b)
    worst = 0.0
    for phase in (0.0, np.pi / 2):
        theta = g @ (ub.T @ np.cos(2 * np.pi * (F_SPIN + d) * t + phase))
        worst = max(worst, np.hypot(theta[1], theta[2]))
    return worst


def blackman(n):
    a = 2 * np.pi * (np.arange(n) - (n - 1) / 2) / n
    return 0.42 + 0.5 * np.cos(a) + 0.08 * np.cos(2 * a)


def with_span(u, span_s, step_s=2.0, beta=7.0):
    step = max(1, round(step_s * FS / NSHIFT))  # windows
    m = max(1, round(span_s * FS / (2 * step * NSHIFT)))
    c = i0(beta * np.sqrt(1 - (np.arange(-m, m + 1) / (m + 1)) ** 2))
    comb = np.zeros(2 * m * step * NSHIFT + 1)
    comb[:: step * NSHIFT] = c / c.sum()
    return np.convolve(u, comb)


OFFSETS = [0.02, 0.025, 0.03, 0.035, 0.04, 0.05, 0.06, 0.07, 0.08, 0.1, 0.25, 0.5]
print("%-28s" % "d (Hz)" + "".join("%9.3f" % d for d in OFFSETS))
for name, u in [("Blackman 41 s", blackman(NKERN)),
                ("+ span 60 s, beta 7", with_span(blackman(NKERN), 60.0)),
                ("+ span 80 s, beta 7 (staff)", with_span(blackman(NKERN), 80.0)),
                ("+ span 100 s, beta 7", with_span(blackman(NKERN), 100.0))]:
    print("%-28s" % name + "".join("%9.1e" % leakage(u, d) for d in OFFSETS))
