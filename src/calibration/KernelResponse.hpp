// The frequency response a calibration's kernels achieve, computed directly from their taps,
// against the 1/alpha they stand for: what `staff tf-response` prints and the kernel tests check
// (docs/calibration.md 9).
#pragma once

#include <complex>

#include "calibration/Calibration.hpp"

namespace staff::calibration {

// G(f) = sum_j g_j e^{2 pi i f (j - c) / fs} of the kernel of kept position c = firstKept() +
// position of one SCS component: the output y(t) for the input e^{2 pi i f t}, e^{2 pi i f t} G(f).
std::complex<double> kernelResponse(const KernelSet& kernels, int component, int position,
                                    double frequencyHz);

// G(f) alpha(f) - 1 at one frequency, the worst kept position (largest magnitude) of a component:
// the relative error of the calibrated amplitude and, as arg(G alpha), of the phase.
struct ResponseError {
  double gain = 0.0;      // |G alpha| - 1
  double phaseRad = 0.0;  // arg(G alpha)
};
ResponseError responseError(const Calibration& calibration, int component, double frequencyHz);

// Figures of one component's kernels, the worst over the kept positions.
struct KernelFigures {
  // max |G(f)| for 0 <= f <= f_cut, over |G(fPassHz)|: what passes below f_cut (offsets, drifts,
  // spin-fit residue), relative to the pass band's start.
  double leakage = 0.0;
  // max |G(f) alpha(f)| for f_cut < f < fPassHz: 1 or less means nothing is amplified beyond
  // 1/alpha.
  double transitionGain = 0.0;
  // sum_j g_j^2: the output variance (nT^2) per unit (V^2) variance of white input noise.
  double noiseGain = 0.0;
};
// Frequencies are sampled every step = min(f_cut, fPassHz - f_cut) / 64 (and at the ends).
KernelFigures kernelFigures(const Calibration& calibration, int component, double fPassHz);

}  // namespace staff::calibration
