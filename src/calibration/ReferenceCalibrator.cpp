// Reference calibrator: the paper's method, one FFT per window and component.
#include "calibration/ReferenceCalibrator.hpp"

#include <algorithm>
#include <cmath>

#include "calibration/Fft.hpp"
#include "calibration/SpanFit.hpp"
#include "calibration/SpinToneTracker.hpp"
#include "calibration/WindowFit.hpp"

namespace staff::calibration {

ReferenceCalibrator::ReferenceCalibrator(const Calibration& calibration) : cal_(calibration) {}

// About 175 lines, on purpose: this is the slow, obviously correct oracle the streaming deconvolver
// is tested against, and it reads as the paper's steps in order (window, spin fit, FFT, 1/alpha or
// the designed kernels by direct convolution, inverse, keep the centre, flags) on one page; split
// into helpers it would no longer be checkable against Sect. 6.3.2 and 6.4.1 at a glance.
std::vector<CalOutputSample> ReferenceCalibrator::calibrate(
    std::span<const CalInputSample> seg) const {
  const CalibrationParams& p = cal_.params();
  const KernelSet& ks = cal_.kernels();
  const int n = p.nkern;
  const auto len = static_cast<std::int64_t>(seg.size());
  std::vector<CalOutputSample> out;
  out.reserve(seg.size());
  RealFft fft(n);
  AlignedBuffer<double> buf(static_cast<std::size_t>(n));
  AlignedBuffer<std::complex<double>> spec(static_cast<std::size_t>(n / 2 + 1));
  std::vector<double> x(static_cast<std::size_t>(n)), cs(static_cast<std::size_t>(n)),
      sn(static_cast<std::size_t>(n));
  std::vector<char> inSeg(static_cast<std::size_t>(n)), valid(static_cast<std::size_t>(n));

  SpinToneTracker tracker(cal_);
  const bool tracking = p.toneTracking != ToneTracking::kOff;
  const bool tracked = tracking || p.toneChangeFlagNt > 0.0;
  std::vector<std::complex<double>> terms;  // the tracker's output terms of window k
  SpinToneTracker ownTracker(cal_, true);   // with a fit span: of the windows' own fits
  // The fit span (beyond the paper): window k is fitted on sum_m c_m x the fit sums of windows
  // k + m S of the segment, computed first for every window.
  const std::int64_t windows = (len + p.nshift - 1) / p.nshift;
  const int delay = ks.fitSpanDelay();
  std::vector<WindowSums> own(delay > 0 ? static_cast<std::size_t>(windows) : 0);
  for (std::int64_t k = 0; delay > 0 && k < windows; ++k) {
    const std::int64_t s = cal_.windowStart(k);
    WindowSums& sums = own[static_cast<std::size_t>(k)];
    for (int j = 0; j < n; ++j) {
      const std::int64_t i = s + j;
      if (i < 0 || i >= len) continue;
      const CalInputSample& in = seg[static_cast<std::size_t>(i)];
      if ((in.flags & core::kBadInputMask) != 0) continue;
      const bool hasPhase = std::isfinite(in.fitPhaseRad);
      const Eigen::Vector3d b(1.0, hasPhase ? std::cos(in.fitPhaseRad) : 0.0,
                              hasPhase ? std::sin(in.fitPhaseRad) : 0.0);
      sums.gram += ks.fitWeight[j] * b * b.transpose();
      for (int c = 0; c < 3; ++c) sums.moments[c] += ks.fitWeight[j] * in.volts[c] * b;
      ++sums.validCount;
      if (hasPhase) ++sums.phaseCount;
    }
  }
  for (std::int64_t k = 0; k < windows; ++k) {
    const std::int64_t s = cal_.windowStart(k);
    bool flaggedInWindow = false;
    WindowSums sums;
    for (int j = 0; j < n; ++j) {
      const std::int64_t i = s + j;
      inSeg[j] = i >= 0 && i < len;
      valid[j] = 0;
      cs[j] = sn[j] = 0.0;
      if (!inSeg[j]) continue;
      const CalInputSample& in = seg[static_cast<std::size_t>(i)];
      const bool bad = (in.flags & core::kBadInputMask) != 0;
      flaggedInWindow |= bad;
      const bool hasPhase = std::isfinite(in.fitPhaseRad);
      if (hasPhase) {
        cs[j] = std::cos(in.fitPhaseRad);
        sn[j] = std::sin(in.fitPhaseRad);
      }
      if (bad) continue;
      valid[j] = 1;
      const double u = p.fitWeights == FitWeights::kWindow ? ks.fitWeight[j] : 1.0;
      const Eigen::Vector3d b(1.0, cs[j], sn[j]);
      sums.gram += u * b * b.transpose();
      for (int c = 0; c < 3; ++c) sums.moments[c] += u * in.volts[c] * b;
      ++sums.validCount;
      if (hasPhase) ++sums.phaseCount;
    }
    const std::int64_t centre = std::clamp<std::int64_t>(s + n / 2, 0, len - 1);
    const double period = seg[static_cast<std::size_t>(centre)].spinPeriodS;
    WindowFit fit = solveWindowFit(sums, p.fit, period, cal_.sampleRateHz());
    // With a span: its fit, and the weight of the window's own (ownFitWeight), each with its own
    // tracking; the outputs, tone and tracking terms weighted so.
    WindowFit spanFit;
    double ownWeight = 0.0;
    if (delay > 0) {
      WindowSums span;
      const auto m = static_cast<std::int64_t>(ks.fitSpanTaps.size() / 2);
      for (std::int64_t i = -m; i <= m; ++i) {
        const std::int64_t w = k + i * ks.fitSpanStep;
        if (w < 0 || w >= windows) continue;
        const double c = ks.fitSpanTaps[static_cast<std::size_t>(i + m)];
        span.gram += c * own[static_cast<std::size_t>(w)].gram;
        for (int comp = 0; comp < 3; ++comp)
          span.moments[comp] += c * own[static_cast<std::size_t>(w)].moments[comp];
        span.validCount += own[static_cast<std::size_t>(w)].validCount;
        span.phaseCount += own[static_cast<std::size_t>(w)].phaseCount;
      }
      spanFit = solveWindowFit(span, p.fit, period, cal_.sampleRateHz());
      std::array<std::complex<double>, 3> alphaAtSpin{1.0, 1.0, 1.0};
      if (std::isfinite(period) && period > 0.0)
        for (int c = 0; c < 3; ++c) alphaAtSpin[c] = cal_.alpha(c, 1.0 / period);
      ownWeight = ownFitWeight(spanFit, fit, p.fitSpan.changeNt, alphaAtSpin);
    }
    const WindowFit& primary = delay > 0 ? spanFit : fit;
    const bool spanChanging = delay > 0 && spanFit.spinFitted && ownWeight > 0.0;
    // The tone's slope from the windows one and two spin periods before (beyond the paper),
    // evaluated every toneTrackingStride windows and extrapolated between (SpinToneTracker).
    SpinToneTracker::Window tw, ownTw;
    if (tracked) tw = tracker.push(k, primary, period);
    if (tracked && delay > 0) ownTw = ownTracker.push(k, fit, period);
    auto tone = tracking ? tracker.toneNt(primary, tw, period) : cal_.spinTone(primary, period);
    if (tracking) {
      terms.assign(tracker.terms(), tracker.terms() + 3 * p.nshift);
      if (!tw.known) std::fill(terms.begin(), terms.end(), 0.0);
    }
    bool termsKnown = tracking && tw.known;
    if (ownWeight > 0.0) {
      const auto ownTone =
          tracking ? ownTracker.toneNt(fit, ownTw, period) : cal_.spinTone(fit, period);
      for (int c = 0; c < 3; ++c)
        tone[c] =
            ownWeight >= 1.0 ? ownTone[c] : (1.0 - ownWeight) * tone[c] + ownWeight * ownTone[c];
      if (tracking) {
        const std::complex<double>* ownTerms = ownTracker.terms();
        for (std::size_t i = 0; i < terms.size(); ++i)
          terms[i] = (1.0 - ownWeight) * terms[i] + (ownTw.known ? ownWeight * ownTerms[i] : 0.0);
        termsKnown = tw.known || ownTw.known;
      }
    }
    if (delay > 0) fit = blendFits(spanFit, fit, ownWeight);

    std::array<std::vector<double>, 3> kept;
    for (int c = 0; c < 3; ++c) {
      for (int j = 0; j < n; ++j) {
        const std::int64_t i = s + j;
        double r = 0.0;
        if (inSeg[j]) {
          const Eigen::Vector3d b(1.0, cs[j], sn[j]);
          r = seg[static_cast<std::size_t>(i)].volts[c] - fit.theta[c].dot(b);
        }
        buf[j] = r;
      }
      kept[c].resize(static_cast<std::size_t>(p.nshift));
      if (p.kernelDesign == KernelDesign::kLeastSquares) {
        // Designed kernels by direct convolution: y(s + c) = sum_j g^(c)_j r_j.
        for (int q = 0; q < p.nshift; ++q) {
          const auto& g = ks.components[c].kernels[q];
          double y = 0.0;
          for (int j = 0; j < n; ++j) y += g[j] * buf[j];
          kept[c][q] = y;
        }
        continue;
      }
      for (int j = 0; j < n; ++j) buf[j] *= ks.window[j];
      fft.forward(buf.data(), spec.data());
      const auto& h = ks.components[c].inverseResponse;
      for (int b = 0; b <= n / 2; ++b) spec[b] *= h[b];
      fft.inverse(spec.data(), buf.data());
      for (int q = 0; q < p.nshift; ++q) kept[c][q] = buf[p.firstKept() + q] / n;
    }
    // With a fit span, also where the span (windows k -+ delay) leaves the segment.
    const bool edge =
        s < 0 || s + n > len ||
        (delay > 0 && (cal_.windowStart(k - delay) < 0 || cal_.windowStart(k + delay) + n > len));
    for (int q = 0; q < p.nshift; ++q) {
      const std::int64_t i = k * p.nshift + q;
      if (i >= len) break;
      CalOutputSample o;
      o.index = i;
      for (int c = 0; c < 3; ++c) {
        o.bNt[c] = kept[c][q];
        if (termsKnown) {
          const double phase = seg[static_cast<std::size_t>(i)].fitPhaseRad;
          o.bNt[c] -= SpinToneTracker::outputTerm(terms[static_cast<std::size_t>(c * p.nshift + q)],
                                                  std::cos(phase), std::sin(phase));
        }
      }
      o.toneNt = tone;
      const double phi = seg[static_cast<std::size_t>(i)].fitPhaseRad;
      o.setFitPhase(phi, std::cos(phi), std::sin(phi));
      o.flags = seg[static_cast<std::size_t>(i)].flags | fit.flags | (edge ? core::kEdge : 0u) |
                (flaggedInWindow ? core::kFlaggedInWindow : 0u) |
                (tw.changing || spanChanging ? core::kSpinToneChanging : 0u);
      out.push_back(o);
    }
  }
  return out;
}

}  // namespace staff::calibration
