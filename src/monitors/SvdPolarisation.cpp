// SvdPolarisation: Santolik et al. (2003) SVD analysis of the magnetic spectral matrix.
#include "monitors/SvdPolarisation.hpp"

#include <cmath>
#include <numbers>

#include "core/Error.hpp"

namespace staff::monitors {

namespace {
constexpr double kDeg = 180.0 / std::numbers::pi;
}  // namespace

const char* polarisationSenseName(PolarisationSense s) {
  switch (s) {
    case PolarisationSense::kRight:
      return "right";
    case PolarisationSense::kLeft:
      return "left";
    case PolarisationSense::kUndetermined:
      return "undetermined";
  }
  return "unknown";
}

void SvdPolarisationConfig::validate(const std::string& prefix) const {
  if (!(minPsdNt2PerHz >= 0.0 && std::isfinite(minPsdNt2PerHz)))
    throw core::ConfigError(prefix + ".min_psd_nt2_per_hz", "must be finite and >= 0",
                            "use 1e-6 (paper 8.2, Fig. 16)");
  if (!(minFrequencyHz >= 0.0 && std::isfinite(minFrequencyHz)))
    throw core::ConfigError(prefix + ".min_frequency_hz", "must be finite and >= 0",
                            "use 0 (every bin but DC) or the lowest frequency of interest");
}

SvdPolarisation::SvdPolarisation(const SvdPolarisationConfig& config) : config_(config) {
  config_.validate();
}

WaveParameters SvdPolarisation::analyse(const Eigen::Matrix3cd& s,
                                        const PolarisationGeometry& geometry) {
  WaveParameters p;
  p.psdTraceNt2PerHz = s.trace().real();
  // Santolik et al. (2003) Eq. (8)-(9): the real 6x3 system [Re S; Im S] v = 0 for B . k = 0.
  Eigen::Matrix<double, 6, 3> a;
  a.topRows<3>() = s.real();
  a.bottomRows<3>() = s.imag();
  if (!a.allFinite()) return p;
  const Eigen::JacobiSVD<Eigen::Matrix<double, 6, 3>> svd(a, Eigen::ComputeFullV);
  const Eigen::Vector3d w = svd.singularValues();
  p.singularValues = {w(0), w(1), w(2)};
  if (!(w(0) > 0.0)) return p;
  p.analysed = true;
  // Eq. (12): planarity; the ellipse's axis ratio w2/w1 (Sect. 3 of the same paper).
  p.planarity = 1.0 - std::sqrt(std::max(w(2), 0.0) / w(0));
  const double axisRatio = w(1) / w(0);
  Eigen::Vector3d k = svd.matrixV().col(2).normalized();
  // The axis about which the field turns counter-clockwise (Im S antisymmetric).
  const Eigen::Vector3d q(s(1, 2).imag(), s(2, 0).imag(), s(0, 1).imag());
  p.ellipticity = axisRatio;
  if (geometry.b0 && geometry.b0->norm() > 0.0) {
    const Eigen::Vector3d b = geometry.b0->v.normalized();
    const double qb = q.dot(b);
    if (std::abs(qb) > 1e-12 * p.psdTraceNt2PerHz) {
      p.sense = qb > 0.0 ? PolarisationSense::kRight : PolarisationSense::kLeft;
      if (qb < 0.0) p.ellipticity = -axisRatio;
    }
    if (k.dot(b) < 0.0) k = -k;
    p.thetaKbDeg = std::atan2(k.cross(b).norm(), k.dot(b)) * kDeg;
    if (geometry.sun && geometry.sun->norm() > 0.0) {
      const Eigen::Vector3d sun = geometry.sun->v.normalized();
      Eigen::Vector3d u = sun - sun.dot(b) * b;  // Sun projected perpendicular to B0
      if (u.norm() > 1e-9) {
        u.normalize();
        const Eigen::Vector3d v = b.cross(u);
        double phi = std::atan2(k.dot(v), k.dot(u)) * kDeg;
        if (phi <= -180.0) phi += 360.0;
        p.phiDeg = phi;
      }
    }
  } else if (k.z() < 0.0) {
    k = -k;
  }
  p.k = core::Vec3<core::frame::Sr2>(k);
  return p;
}

SvdPolarisation::Result SvdPolarisation::process(std::span<const Eigen::Matrix3cd> matrices,
                                                 double binHz, const PolarisationGeometry& geometry,
                                                 std::span<WaveParameters> out) {
  STAFF_ASSERT(out.size() >= matrices.size(), "one output per spectral matrix");
  Result r;
  for (std::size_t k = 0; k < matrices.size(); ++k) {
    const double f = static_cast<double>(k) * binHz;
    const double trace = matrices[k].trace().real();
    if (k == 0 || f < config_.minFrequencyHz) {
      out[k] = WaveParameters{};
      ++r.outOfRange;
    } else if (!(trace >= config_.minPsdNt2PerHz)) {
      out[k] = WaveParameters{};
      ++r.belowThreshold;
    } else {
      out[k] = analyse(matrices[k], geometry);
      if (out[k].analysed)
        ++r.analysed;
      else
        ++r.belowThreshold;
    }
    out[k].frequencyHz = f;
    out[k].psdTraceNt2PerHz = trace;
  }
  totals_.analysed += r.analysed;
  totals_.belowThreshold += r.belowThreshold;
  totals_.outOfRange += r.outOfRange;
  return r;
}

}  // namespace staff::monitors
