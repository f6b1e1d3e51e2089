"""The STAFF-SC ground sensitivity (noise-equivalent magnetic induction) drawn on the averaged PSD
panel, read from the project's one sensitivity table, config/sensitivity/staff-sc-sensitivity.csv
(the noise-floor monitor, src/monitors/SensitivityCurve, reads the same file; environment variable
STAFF_SENSITIVITY_TABLE overrides the path).

The table's `sensor` column is the ground sensitivity of Robert et al. (2014), Geosci. Instrum.
Method. Data Syst. 3, 153-177, Sect. 4, Fig. 8 (green line, measured at Chambon-la-Foret); the
paper's text gives no values and the figure is not digitised here. The numbers are the ones the
instrument team publishes for the Cluster search coils (LPP, "Cluster/STAFF", technical
properties): 0.5 pT/sqrt(Hz) at 10 Hz, 0.05 pT/sqrt(Hz) at 100 Hz and 0.012 pT/sqrt(Hz) at 1 kHz
(the table's `anchors_hz_pt` comment). Between those points the curve is a straight line in log-log;
below 10 Hz it continues with the 10-100 Hz slope, f^-1 in amplitude, the behaviour of a search coil
whose gain falls as f below its corner (preamplifier noise divided by the gain). So the PSD is
(0.5 pT)^2/Hz x (10 Hz / f)^2 = 2.5e-7 nT^2/Hz x (10 Hz / f)^2 below 100 Hz: 2.5e-5 nT^2/Hz at 1 Hz,
2.5e-3 nT^2/Hz at 0.1 Hz.

Checks against the paper, as orders of magnitude only: its Fig. 16 thresholds polarisation
parameters at a PSD of 1e-6 nT^2/Hz in the 1-10 Hz waveform band (this curve: 2.5e-5 .. 2.5e-7);
Sect. 9.4.1 has the search-coil and FGM sensitivities crossing near 0.7 Hz (this curve: 5e-5
nT^2/Hz there, about 7 pT/sqrt(Hz)). It is a guide for the eye, not a calibration product: the
in-flight noise also carries the filters' cut-offs (10 Hz NBR, 180 Hz HBR; the table's `nbr` and
`hbr` columns add the ADC quantisation through the instrument model, docs/science-monitors.md) and,
on X and Y, the spin (paper Sect. 4, 9.4.5), which this curve does not.
"""

import os

import numpy as np

_HERE = os.path.dirname(os.path.abspath(__file__))
# The source tree's config/sensitivity, else the installed share/staff/sensitivity (cmake --install
# puts this package in share/staff/python/staffql); STAFF_SENSITIVITY_TABLE overrides both.
_CANDIDATES = [os.path.join(_HERE, "..", "..", "..", "config", "sensitivity", "staff-sc-sensitivity.csv"),
               os.path.join(_HERE, "..", "..", "sensitivity", "staff-sc-sensitivity.csv")]
_DEFAULT_TABLE = next((c for c in _CANDIDATES if os.path.exists(c)), _CANDIDATES[0])
TABLE_PATH = os.path.normpath(os.environ.get("STAFF_SENSITIVITY_TABLE", _DEFAULT_TABLE))
HEADER = "frequency_hz,sensor_nt2_per_hz,nbr_nt2_per_hz,hbr_nt2_per_hz"


def _load(path):
    anchors, rows, header = None, [], False
    with open(path, encoding="ascii") as f:
        for line in f:
            line = line.strip()
            if line.startswith("# anchors_hz_pt:"):
                pairs = line.split(":", 1)[1].split(",")
                anchors = tuple(tuple(float(x) for x in p.split()) for p in pairs)
            if not line or line.startswith("#"):
                continue
            if not header:
                if line != HEADER:
                    raise ValueError(f"{path}: header is not {HEADER!r}")
                header = True
                continue
            rows.append([float(x) for x in line.split(",")])
    if not header or len(rows) < 2 or anchors is None:
        raise ValueError(f"{path}: not a sensitivity table (header, rows, anchors_hz_pt)")
    return anchors, np.array(rows)


# (frequency Hz, amplitude pT/sqrt(Hz)) anchor points, and the table (columns as HEADER).
ANCHORS_HZ_PT, TABLE = _load(TABLE_PATH)
SOURCE = ("approx. ground sensitivity (Robert et al. 2014 Fig. 8 order of magnitude; "
          "0.5 pT/rtHz at 10 Hz, f^-1 below 100 Hz)")
COLUMNS = {"sensor": 1, "nbr": 2, "hbr": 3}


def psd_nt2_per_hz(frequency_hz, column="sensor"):
    """The table's PSD, nT^2/Hz, at the given frequencies (> 0): linear in log f and log PSD between
    rows, the end segments' slopes beyond (as src/monitors/SensitivityCurve.cpp reads it)."""
    f = np.asarray(frequency_hz, dtype=float)
    lf = np.log10(TABLE[:, 0])
    lp = np.log10(TABLE[:, COLUMNS[column]])
    x = np.log10(np.clip(f, 1e-12, None))
    i = np.clip(np.searchsorted(lf, x, side="right"), 1, len(lf) - 1) - 1
    y = lp[i] + (lp[i + 1] - lp[i]) * (x - lf[i]) / (lf[i + 1] - lf[i])
    return 10.0 ** y


def nemi_pt_per_rthz(frequency_hz):
    """Noise-equivalent magnetic induction, pT/sqrt(Hz), at the given frequencies (> 0)."""
    return np.sqrt(psd_nt2_per_hz(frequency_hz)) * 1e3
