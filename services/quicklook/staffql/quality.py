"""Per-sample quality bits (a copy of src/core/QualityFlags.hpp, checked against it by
tests/quicklook/test_staffql.py) and how the quicklook draws them (docs/quicklook.md)."""

SLEW_LIMITED = 1 << 0
ADC_SATURATED = 1 << 1
EDGE = 1 << 2
NO_SPIN_FIT = 1 << 3
SPIN_PHASE_EXTRAPOLATED = 1 << 4
ATTITUDE_MISSING = 1 << 5
SPIN_PHASE_SUSPECT = 1 << 6
FLAGGED_IN_WINDOW = 1 << 7
SLEW_LIMITED_X = 1 << 8
SLEW_LIMITED_Y = 1 << 9
SLEW_LIMITED_Z = 1 << 10
ADC_SATURATED_X = 1 << 11
ADC_SATURATED_Y = 1 << 12
ADC_SATURATED_Z = 1 << 13
NO_SPIN_MODEL = 1 << 14
GSE_HIGH_PASS_EDGE = 1 << 15
SPIN_TONE_CHANGING = 1 << 16

# Name in the C++ enum (kSlewLimited ...) -> value; the consistency test compares the two.
CPP_NAMES = {
    "kSlewLimited": SLEW_LIMITED, "kAdcSaturated": ADC_SATURATED, "kEdge": EDGE,
    "kNoSpinFit": NO_SPIN_FIT, "kSpinPhaseExtrapolated": SPIN_PHASE_EXTRAPOLATED,
    "kAttitudeMissing": ATTITUDE_MISSING, "kSpinPhaseSuspect": SPIN_PHASE_SUSPECT,
    "kFlaggedInWindow": FLAGGED_IN_WINDOW, "kSlewLimitedX": SLEW_LIMITED_X,
    "kSlewLimitedY": SLEW_LIMITED_Y, "kSlewLimitedZ": SLEW_LIMITED_Z,
    "kAdcSaturatedX": ADC_SATURATED_X, "kAdcSaturatedY": ADC_SATURATED_Y,
    "kAdcSaturatedZ": ADC_SATURATED_Z, "kNoSpinModel": NO_SPIN_MODEL,
    "kGseHighPassEdge": GSE_HIGH_PASS_EDGE, "kSpinToneChanging": SPIN_TONE_CHANGING,
}

# Greyed out: the calibrated value itself is not trustworthy. EDGE: the kernel window reaches
# outside the segment (first/last ~Nkern/2 samples); NO_SPIN_FIT / NO_SPIN_MODEL: the spin tone or
# the despin phase is unknown; SLEW_LIMITED / ADC_SATURATED: the input sample was not the true one.
MASK_GREY = EDGE | NO_SPIN_FIT | NO_SPIN_MODEL | SLEW_LIMITED | ADC_SATURATED
# Drawn normally, with an orange tick along the bottom of the panel: usable with care. A flagged
# input elsewhere in the kernel window, a despin phase extrapolated / near a disagreeing pulse, or
# a DC field changing fast across the window (its residue below ~2 f_spin is in the waveform).
MASK_CAUTION = (FLAGGED_IN_WINDOW | SPIN_PHASE_EXTRAPOLATED | SPIN_PHASE_SUSPECT | ATTITUDE_MISSING
                | SPIN_TONE_CHANGING)
