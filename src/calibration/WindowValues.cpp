// Window values by direct dot products (the deconvolver's direct path and the blocks' reference).
#include "calibration/WindowValues.hpp"

#include <algorithm>

#include "calibration/Calibration.hpp"
#include "calibration/SampleHistory.hpp"

namespace staff::calibration {

void directWindowValues(const Calibration& calibration, const SampleHistory& h, int nb,
                        std::int64_t k, WindowValues& wv) {
  const CalibrationParams& p = calibration.params();
  const KernelSet& ks = calibration.kernels();
  const int n = p.nkern, d = p.nshift;
  const std::int64_t s = calibration.windowStart(k);
  const int j0 = static_cast<int>(std::max<std::int64_t>(0, -s));
  const int j1 = static_cast<int>(std::min<std::int64_t>(n, h.length() - s));
  std::fill(wv.v.begin(), wv.v.end(), 0.0);
  wv.sums = WindowSums{};
  const bool windowWeights = p.fitWeights == FitWeights::kWindow;
  const auto& cosines = h.cosines();
  const auto& sines = h.sines();
  const auto& valid = h.valid();
  for (int j = j0; j < j1; ++j) {
    const std::size_t i = h.at(s + j);
    const double cs = cosines[i], sn = sines[i];
    for (int c = 0; c < 3; ++c) {
      const double v = h.volts(c)[i];
      for (int q = 0; q < d; ++q) {
        const double g = ks.components[c].kernels[q][j];
        const int cq = c * d + q;
        wv.a(cq) += g * v;
        if (nb >= 1) wv.p(cq, 0) += g;
        if (nb == 3) {
          wv.p(cq, 1) += g * cs;
          wv.p(cq, 2) += g * sn;
        }
      }
    }
    if (nb > 0 && valid[i] != 0.0) {
      const double u = windowWeights ? ks.fitWeight[j] : 1.0;
      const Eigen::Vector3d b(1.0, cs, sn);
      if (nb == 3) {
        wv.sums.gram += u * b * b.transpose();
        for (int c = 0; c < 3; ++c) wv.sums.moments[c] += (u * h.volts(c)[i]) * b;
      } else {
        wv.sums.gram(0, 0) += u;
        for (int c = 0; c < 3; ++c) wv.sums.moments[c](0) += u * h.volts(c)[i];
      }
    }
  }
  wv.sums.validCount = h.validIn(s, s + n);
  wv.sums.phaseCount = h.phasedIn(s, s + n);
}

}  // namespace staff::calibration
