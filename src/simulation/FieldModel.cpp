// The simulated field in GSE.
#include "simulation/FieldModel.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "simulation/RandomStream.hpp"

namespace staff::simulation {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

// 2 pi (f t + phase / 2 pi) reduced to one turn before the multiplication by 2 pi.
double cycleAngle(double f, double t) {
  const double c = f * t;
  return 2.0 * kPi * (c - std::floor(c));
}

}  // namespace

FieldModel::FieldModel(const ScenarioSpec& spec, double fMaxHz) : dc_(spec.dcField) {
  axis_ = dc_.rotationAxisGse.normalized();
  rateRadPerS_ = dc_.rotationRateDegPerS * kDeg;
  for (const WaveSpec& w : spec.waves) {
    Eigen::Vector3d b0 = dcGse(w.startS);
    b0 = b0.norm() > 0.0 ? Eigen::Vector3d(b0.normalized()) : Eigen::Vector3d::UnitZ();
    Eigen::Vector3d u = Eigen::Vector3d::UnitX() - b0.dot(Eigen::Vector3d::UnitX()) * b0;
    if (u.norm() < 1e-6) u = Eigen::Vector3d::UnitY() - b0.dot(Eigen::Vector3d::UnitY()) * b0;
    u.normalize();
    const Eigen::Vector3d v = b0.cross(u);
    const double th = w.thetaKbDeg * kDeg, ph = w.phiDeg * kDeg;
    const Eigen::Vector3d k =
        std::cos(th) * b0 + std::sin(th) * (std::cos(ph) * u + std::sin(ph) * v);
    Eigen::Vector3d p = b0 - b0.dot(k) * k;
    if (p.norm() < 1e-9) p = u - u.dot(k) * k;
    const Eigen::Vector3d e1 = p.normalized();
    WaveGeometry g;
    g.frequencyHz = w.frequencyHz;
    g.phaseRad = w.phaseDeg * kDeg;
    g.startS = w.startS;
    g.stopS = w.stopS > 0.0 ? w.stopS : spec.durationS;
    g.rampS = w.rampS;
    const std::complex<double> i(0.0, 1.0);
    if (w.polarisation == Polarisation::kLinear) {
      const Eigen::Vector3d e2 = k.cross(e1);
      const double psi = w.oscillationAngleDeg * kDeg;
      g.amplitude =
          (w.amplitudeNt * (std::cos(psi) * e1 + std::sin(psi) * e2)).cast<std::complex<double>>();
    } else {
      const Eigen::Vector3d n = k.dot(b0) < 0.0 ? Eigen::Vector3d(-k) : k;
      const Eigen::Vector3d e2 = n.cross(e1);
      const double s = w.polarisation == Polarisation::kRight ? 1.0 : -1.0;
      g.amplitude = w.amplitudeNt *
                    (e1.cast<std::complex<double>>() - i * s * e2.cast<std::complex<double>>());
    }
    waves_.push_back(g);
  }
  const TurbulenceSpec& t = spec.turbulence;
  if (t.levelAt1HzNt2PerHz > 0.0) {
    const double fMax = t.fMaxHz > 0.0 ? t.fMaxHz : fMaxHz;
    const int bands = static_cast<int>(std::ceil(std::log10(fMax / t.fMinHz) * t.tonesPerDecade));
    const double ratio = std::pow(fMax / t.fMinHz, 1.0 / bands);
    RandomStream rng(spec.seed, "turbulence");
    for (int c = 0; c < 3; ++c) {
      for (int b = 0; b < bands; ++b) {
        const double lo = t.fMinHz * std::pow(ratio, b), hi = lo * ratio;
        Tone tone;
        tone.component = c;
        tone.frequencyHz = lo + (hi - lo) * rng.uniform();
        const double psd = t.levelAt1HzNt2PerHz * std::pow(tone.frequencyHz, -t.index);
        tone.amplitudeNt = std::sqrt(2.0 * psd * (hi - lo));
        tone.phaseRad = 2.0 * kPi * rng.uniform();
        tones_.push_back(tone);
      }
    }
  }
}

Eigen::Vector3d FieldModel::dcGse(double tS) const {
  Eigen::Vector3d b = dc_.levelGseNt;
  if (rateRadPerS_ != 0.0) b = Eigen::AngleAxisd(rateRadPerS_ * tS, axis_) * b;
  for (const RampSpec& r : dc_.ramps) b += r.fraction(tS) * r.changeGseNt;
  if (dc_.reversal) {
    const ReversalSpec& r = *dc_.reversal;
    const double x = std::clamp((tS - r.atS) / r.durationS, 0.0, 1.0);
    const double h = 0.5 * (1.0 - std::cos(kPi * x));
    b *= 1.0 - (1.0 + r.afterScale) * h;
  }
  return b;
}

double FieldModel::envelope(const WaveGeometry& w, double tS) {
  if (tS < w.startS || tS > w.stopS) return 0.0;
  if (w.rampS <= 0.0) return 1.0;
  const double in = (tS - w.startS) / w.rampS, out = (w.stopS - tS) / w.rampS;
  const double x = std::min({in, out, 1.0});
  return 0.5 * (1.0 - std::cos(kPi * x));
}

Eigen::Vector3d FieldModel::wavesGse(double tS, double bandLimitHz) const {
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const WaveGeometry& w : waves_) {
    if (w.frequencyHz >= bandLimitHz) continue;
    const double e = envelope(w, tS);
    if (e == 0.0) continue;
    const std::complex<double> rot = std::polar(e, cycleAngle(w.frequencyHz, tS) + w.phaseRad);
    b += (w.amplitude * rot).real();
  }
  return b;
}

void FieldModel::addTurbulence(double t0S, double dtS, double bandLimitHz,
                               std::span<Eigen::Vector3d> out) const {
  for (const Tone& tone : tones_) {
    if (tone.frequencyHz >= bandLimitHz) continue;
    std::complex<double> z =
        std::polar(tone.amplitudeNt, cycleAngle(tone.frequencyHz, t0S) + tone.phaseRad);
    const std::complex<double> step = std::polar(1.0, cycleAngle(tone.frequencyHz, dtS));
    for (Eigen::Vector3d& v : out) {
      v(tone.component) += z.real();
      z *= step;
    }
  }
}

Eigen::Vector3d FieldModel::turbulenceGse(double tS, double bandLimitHz) const {
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const Tone& tone : tones_)
    if (tone.frequencyHz < bandLimitHz)
      b(tone.component) +=
          tone.amplitudeNt * std::cos(cycleAngle(tone.frequencyHz, tS) + tone.phaseRad);
  return b;
}

}  // namespace staff::simulation
