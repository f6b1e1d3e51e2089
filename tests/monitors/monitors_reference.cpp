// Writes what the Python reference tests compare against
// (tests/monitors/check_monitors_reference.py):
//   staff_monitors_reference svd OUT       spectral matrices (random plane waves, elliptical and
//                                          linear, with anisotropic noise; random B0 and Sun) and
//                                          SvdPolarisation::analyse's results for each
//   staff_monitors_reference sensitivity OUT  the sensitivity table as SensitivityCurve reads it,
//   at
//                                          frequencies between and on its rows, per column
// One case per line, whitespace-separated numbers (the header line names the columns).
#include <cmath>
#include <complex>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>

#include "monitors/SensitivityCurve.hpp"
#include "monitors/SvdPolarisation.hpp"

namespace {

using staff::monitors::PolarisationGeometry;
using staff::monitors::SvdPolarisation;
using V3 = staff::core::Vec3<staff::core::frame::Sr2>;

Eigen::Vector3d randomUnit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
}

// A spectral matrix: 1 to 3 plane waves (random k, polarisation ellipse normal to k with a random
// axis ratio and sense), plus noise of a random anisotropic covariance at 1e-4 to 1e-1 of the
// waves.
Eigen::Matrix3cd randomMatrix(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> n(0.0, 1.0);
  const std::complex<double> i(0.0, 1.0);
  Eigen::Matrix3cd s = Eigen::Matrix3cd::Zero();
  const int waves = 1 + static_cast<int>(u(rng) * 2.999);
  for (int w = 0; w < waves; ++w) {
    const Eigen::Vector3d k = randomUnit(rng);
    const Eigen::Vector3d e1 = k.unitOrthogonal(), e2 = k.cross(e1);
    const double a = std::pow(10.0, -1.0 + 2.0 * u(rng)) / (w + 1.0);
    const double ratio = u(rng) < 0.1 ? 0.0 : u(rng);
    const double sense = u(rng) < 0.5 ? 1.0 : -1.0;
    const double turn = 2.0 * std::numbers::pi * u(rng);
    const Eigen::Vector3d f1 = std::cos(turn) * e1 + std::sin(turn) * e2, f2 = k.cross(f1);
    const Eigen::Vector3cd amp =
        a * (f1.cast<std::complex<double>>() - i * sense * ratio * f2.cast<std::complex<double>>());
    s += amp * amp.adjoint();
  }
  const double level = s.trace().real() * std::pow(10.0, -4.0 + 3.0 * u(rng));
  for (int j = 0; j < 4; ++j) {
    Eigen::Vector3cd z;
    for (int c = 0; c < 3; ++c) z[c] = std::complex<double>(n(rng), n(rng));
    s += level / 8.0 * z * z.adjoint();
  }
  return s;
}

int writeSvd(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return 1;
  std::fprintf(f,
               "# 18 S (re, im row-major) | b0 x y z | sun x y z | planarity ellipticity sense(1 "
               "R, -1 L, 0) "
               "kx ky kz theta_deg phi_deg w1 w2 w3\n");
  std::mt19937_64 rng(20030101);
  for (int c = 0; c < 600; ++c) {
    const Eigen::Matrix3cd s = randomMatrix(rng);
    PolarisationGeometry g{V3(randomUnit(rng) * 40.0), V3(randomUnit(rng))};
    if (c % 50 == 0) g.sun.reset();  // no Sun: phi NaN
    const auto p = SvdPolarisation::analyse(s, g);
    for (int r = 0; r < 3; ++r)
      for (int q = 0; q < 3; ++q) std::fprintf(f, "%.17g %.17g ", s(r, q).real(), s(r, q).imag());
    const Eigen::Vector3d sun = g.sun ? g.sun->v : Eigen::Vector3d::Constant(std::nan(""));
    std::fprintf(f, "%.17g %.17g %.17g %.17g %.17g %.17g ", g.b0->x(), g.b0->y(), g.b0->z(),
                 sun.x(), sun.y(), sun.z());
    const int sense = p.sense == staff::monitors::PolarisationSense::kRight  ? 1
                      : p.sense == staff::monitors::PolarisationSense::kLeft ? -1
                                                                             : 0;
    std::fprintf(f, "%.17g %.17g %d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", p.planarity,
                 p.ellipticity, sense, p.k.x(), p.k.y(), p.k.z(), p.thetaKbDeg, p.phiDeg,
                 p.singularValues[0], p.singularValues[1], p.singularValues[2]);
  }
  return std::fclose(f) == 0 ? 0 : 1;
}

int writeSensitivity(const std::string& table, const std::string& path) {
  const auto curve = staff::monitors::SensitivityCurve::load(table);
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return 1;
  std::fprintf(f, "# frequency_hz sensor nbr hbr (nT^2/Hz, as SensitivityCurve reads %s)\n",
               table.c_str());
  for (double x = -2.5; x < 3.8; x += 0.00731) {
    const double fr = std::pow(10.0, x);
    std::fprintf(f, "%.17g %.17g %.17g %.17g\n", fr,
                 curve.psdNt2PerHz(fr, staff::monitors::SensitivityColumn::kSensor),
                 curve.psdNt2PerHz(fr, staff::monitors::SensitivityColumn::kNbr),
                 curve.psdNt2PerHz(fr, staff::monitors::SensitivityColumn::kHbr));
  }
  return std::fclose(f) == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "";
  if (mode == "svd" && argc == 3) return writeSvd(argv[2]);
  if (mode == "sensitivity" && argc == 4) return writeSensitivity(argv[2], argv[3]);
  std::fprintf(stderr, "usage: %s svd OUT | sensitivity TABLE.csv OUT\n", argv[0]);
  return 2;
}
