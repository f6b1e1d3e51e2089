"""An approximation of the STAFF-SC ground sensitivity (noise-equivalent magnetic induction) drawn
on the averaged PSD panel.

Robert et al. (2014), Geosci. Instrum. Method. Data Syst. 3, 153-177, Sect. 4, Fig. 8 shows the
sensitivity measured on the ground at Chambon-la-Foret (green line); the paper's text gives no
values and the figure is not digitised here. The numbers used are the ones the instrument team
publishes for the Cluster search coils (LPP, "Cluster/STAFF", technical properties): 0.5 pT/sqrt(Hz)
at 10 Hz, 0.05 pT/sqrt(Hz) at 100 Hz and 0.012 pT/sqrt(Hz) at 1 kHz. Between those points the curve
is a straight line in log-log; below 10 Hz it continues with the 10-100 Hz slope, f^-1 in
amplitude, the behaviour of a search coil whose gain falls as f below its corner (preamplifier
noise divided by the gain). So the PSD is (0.5 pT)^2/Hz x (10 Hz / f)^2 = 2.5e-7 nT^2/Hz x
(10 Hz / f)^2 below 100 Hz: 2.5e-5 nT^2/Hz at 1 Hz, 2.5e-3 nT^2/Hz at 0.1 Hz.

Checks against the paper, as orders of magnitude only: its Fig. 16 thresholds polarisation
parameters at a PSD of 1e-6 nT^2/Hz in the 1-10 Hz waveform band (this curve: 2.5e-5 .. 2.5e-7);
Sect. 9.4.1 has the search-coil and FGM sensitivities crossing near 0.7 Hz (this curve: 5e-5
nT^2/Hz there, about 7 pT/sqrt(Hz)). It is a guide for the eye, not a calibration product: the
in-flight noise also carries the filters' cut-offs (10 Hz NBR, 180 Hz HBR) and, on X and Y, the
spin (paper Sect. 4, 9.4.5), which this curve does not.
"""

import numpy as np

# (frequency Hz, amplitude pT/sqrt(Hz)) anchor points, see above.
ANCHORS_HZ_PT = ((10.0, 0.5), (100.0, 0.05), (1000.0, 0.012))
SOURCE = ("approx. ground sensitivity (Robert et al. 2014 Fig. 8 order of magnitude; "
          "0.5 pT/rtHz at 10 Hz, f^-1 below 100 Hz)")


def nemi_pt_per_rthz(frequency_hz):
    """Noise-equivalent magnetic induction, pT/sqrt(Hz), at the given frequencies (> 0)."""
    f = np.asarray(frequency_hz, dtype=float)
    lf = np.log10([a[0] for a in ANCHORS_HZ_PT])
    la = np.log10([a[1] for a in ANCHORS_HZ_PT])
    x = np.log10(np.clip(f, 1e-6, None))
    # Interpolate between anchors; extrapolate with the first (below) and last (above) slope.
    slope_lo = (la[1] - la[0]) / (lf[1] - lf[0])
    slope_hi = (la[2] - la[1]) / (lf[2] - lf[1])
    y = np.interp(x, lf, la)
    y = np.where(x < lf[0], la[0] + slope_lo * (x - lf[0]), y)
    y = np.where(x > lf[-1], la[-1] + slope_hi * (x - lf[-1]), y)
    return 10.0 ** y


def psd_nt2_per_hz(frequency_hz):
    """The same as a power spectral density, nT^2/Hz (1 pT = 1e-3 nT)."""
    return (nemi_pt_per_rthz(frequency_hz) * 1e-3) ** 2
