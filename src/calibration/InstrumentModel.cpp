// Analytic instrument model.
#include "calibration/InstrumentModel.hpp"

#include <cmath>
#include <numbers>

namespace staff::calibration {

using cd = std::complex<double>;

InstrumentModelParams InstrumentModelParams::nominal(core::BitRate rate) {
  InstrumentModelParams p;
  p.lowPassHz = rate == core::BitRate::kNbr ? 10.0 : 180.0;
  return p;
}

InstrumentModelParams InstrumentModelParams::unit(core::BitRate rate, int spacecraft, int axis) {
  InstrumentModelParams p = nominal(rate);
  // Smooth, deterministic spreads (gain 0.35%, corners 0.25%, low-pass 0.1%): no two units alike,
  // all within the paper's 2% of one another over 0.1-180 Hz (tested).
  const double s = static_cast<double>(spacecraft), a = static_cast<double>(axis);
  p.gainVPerNt *= 1.0 + 0.0035 * std::sin(1.7 * s + 2.3 * a + 0.4);
  p.coilCornerHz *= 1.0 + 0.0025 * std::cos(2.9 * s + 1.1 * a);
  p.preampHighPassHz *= 1.0 + 0.0025 * std::sin(0.7 * s + 3.1 * a + 1.0);
  p.lowPassHz *= 1.0 + 0.001 * std::cos(1.3 * s + 0.9 * a + 2.0);
  return p;
}

std::complex<double> instrumentResponse(const InstrumentModelParams& p, double frequencyHz) {
  const double f = std::abs(frequencyHz);
  const cd jc(0.0, f / p.coilCornerHz);
  const cd jh(0.0, f / p.preampHighPassHz);
  cd value = p.gainVPerNt * (jc / (1.0 + jc)) * (jh / (1.0 + jh));
  // Butterworth low-pass of order n: poles on the unit circle, s_k = exp(i pi (2k + n - 1) / (2n)).
  const cd s(0.0, f / p.lowPassHz);
  const int n = p.lowPassOrder;
  for (int k = 1; k <= n; ++k) {
    const cd pole = std::polar(1.0, std::numbers::pi * (2.0 * k + n - 1.0) / (2.0 * n));
    value *= -pole / (s - pole);  // each factor is 1 at s = 0
  }
  return frequencyHz < 0 ? std::conj(value) : value;
}

std::vector<double> logFrequencies(double fMinHz, double fMaxHz, int perDecade) {
  std::vector<double> f;
  const double l0 = std::log10(fMinHz), l1 = std::log10(fMaxHz);
  const int n = static_cast<int>(std::ceil((l1 - l0) * perDecade));
  for (int i = 0; i <= n; ++i) f.push_back(std::pow(10.0, l0 + (l1 - l0) * i / n));
  return f;
}

std::vector<double> modelFrequencies(const InstrumentModelParams& p, double fMinHz, double fMaxHz,
                                     double tolerance) {
  std::vector<double> f = logFrequencies(fMinHz, fMaxHz, 10);
  for (int pass = 0; pass < 30; ++pass) {
    std::vector<double> next{f.front()};
    bool refined = false;
    for (std::size_t i = 0; i + 1 < f.size(); ++i) {
      const double mid = std::sqrt(f[i] * f[i + 1]);
      const TransferFunction two = modelTable(p, {f[i], f[i + 1]}, "interval");
      const cd m = instrumentResponse(p, mid);
      if (std::abs(two.evaluate(mid) - m) > tolerance * std::abs(m)) {
        next.push_back(mid);
        refined = true;
      }
      next.push_back(f[i + 1]);
    }
    f.swap(next);
    if (!refined) break;
  }
  return f;
}

TransferFunction modelTable(const InstrumentModelParams& p,
                            const std::vector<double>& frequenciesHz, std::string source) {
  std::vector<TransferFunctionNode> nodes;
  for (double f : frequenciesHz) {
    const cd a = instrumentResponse(p, f);
    nodes.push_back({f, std::abs(a), std::arg(a) * 180.0 / std::numbers::pi});
  }
  return TransferFunction(std::move(nodes), std::move(source));
}

}  // namespace staff::calibration
