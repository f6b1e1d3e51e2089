// SvdPolarisation: wave planarity, ellipticity and sense, wave-vector direction, theta(k, B0) and
// the azimuth phi from the magnetic spectral matrix by singular value decomposition (Santolik,
// Parrot and Lefeuvre 2003, Radio Sci. 38(1), 1010; paper 8.2 and Fig. 16).
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>

#include "core/Vec3.hpp"

namespace staff::monitors {

struct SvdPolarisationConfig {
  // Cells whose PSD trace (sum of the three components' PSDs) is below this are not analysed: the
  // paper's Fig. 16 threshold (8.2), well above the sensor noise in the waveform bands.
  double minPsdNt2PerHz = 1e-6;
  // Bins below this frequency are not analysed (0: all but DC). The DC bin never is.
  double minFrequencyHz = 0.0;

  void validate(const std::string& prefix = "monitors.polarisation") const;  // core::ConfigError
};

// What the directions are measured against, in SR2 (unit or not; nullopt when not known).
struct PolarisationGeometry {
  std::optional<core::Vec3<core::frame::Sr2>> b0;   // ambient field (FGM rotated into SR2)
  std::optional<core::Vec3<core::frame::Sr2>> sun;  // spacecraft-Sun direction (GSE +X in SR2)
};

// Sense of polarisation relative to B0.
enum class PolarisationSense : std::uint8_t {
  kRight,         // turning counter-clockwise about B0 (the electrons' sense): q . B0 > 0
  kLeft,          // the ions' sense: q . B0 < 0
  kUndetermined,  // no B0, or q . b0 = 0 to rounding (e.g. a linear wave)
};
const char* polarisationSenseName(PolarisationSense s);

// The analysis of one spectral matrix. Conventions (also in docs/science-monitors.md):
//  - S_ij = <B_i B_j*> with the FFT sign e^{-2 pi i k n / N} (SpectralMatrix); the real 6x3 matrix
//    A = [Re S; Im S] = U W V^T (Santolik et al. 2003, Eq. 8-9), singular values w1 >= w2 >= w3.
//  - planarity F = 1 - sqrt(w3 / w1) in [0, 1] (their Eq. 12): 1 for a single plane wave.
//  - ellipticity = +-(w2 / w1): |.| in [0, 1] is the ratio of the polarisation ellipse's axes (1
//    circular, 0 linear); the sign is the sense relative to B0, + right-handed, - left-handed,
//    from q = (Im S_yz, Im S_zx, Im S_xy), the axis about which the field turns counter-clockwise
//    (for B = Re[(e1 - i e2) e^{i w t}], q is along e1 x e2): sign(q . B0). Unsigned (>= 0) when
//    the sense is undetermined.
//  - k: the right singular vector of w3 (B . k = 0 for a plane wave), unit, in SR2. A magnetic
//    measurement cannot give the sign of k: it is chosen with k . B0 >= 0 (without B0: k_z >= 0).
//    So theta_kB = angle(k, B0) is in [0, 90] deg.
//  - phi: azimuth of k about B0, in (-180, 180] deg, 0 toward the Sun direction projected
//    perpendicular to B0 (the paper's Fig. 16), +90 toward b0 x (that projection): right-handed
//    about B0. NaN without B0 or Sun, or when the Sun lies along B0.
struct WaveParameters {
  double frequencyHz = 0.0;
  double psdTraceNt2PerHz = 0.0;  // trace(S): total magnetic PSD
  bool analysed = false;          // trace above the threshold and the bin in range
  double planarity = std::numeric_limits<double>::quiet_NaN();
  double ellipticity = std::numeric_limits<double>::quiet_NaN();
  PolarisationSense sense = PolarisationSense::kUndetermined;
  core::Vec3<core::frame::Sr2> k{std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0};
  double thetaKbDeg = std::numeric_limits<double>::quiet_NaN();  // NaN without B0
  double phiDeg = std::numeric_limits<double>::quiet_NaN();
  std::array<double, 3> singularValues{};  // w1 >= w2 >= w3 (of A, nT^2/Hz)
};

// Stateless apart from its configuration and counters; no allocation. Not thread-safe (counters).
class SvdPolarisation {
 public:
  explicit SvdPolarisation(const SvdPolarisationConfig& config);

  struct Result {
    std::size_t analysed = 0;        // bins analysed
    std::size_t belowThreshold = 0;  // bins whose trace was below minPsdNt2PerHz
    std::size_t outOfRange = 0;      // DC and bins below minFrequencyHz
  };
  // Bin k of `matrices` is at k * binHz; out[k] gets its parameters (out.size() >=
  // matrices.size()).
  Result process(std::span<const Eigen::Matrix3cd> matrices, double binHz,
                 const PolarisationGeometry& geometry, std::span<WaveParameters> out);

  // One matrix, whatever its trace (the method itself; process() applies the selection).
  static WaveParameters analyse(const Eigen::Matrix3cd& s, const PolarisationGeometry& geometry);

  void reset() { totals_ = {}; }
  const Result& totals() const { return totals_; }  // since construction or reset()

 private:
  SvdPolarisationConfig config_;  // validated settings
  Result totals_;                 // summed over process() calls
};

}  // namespace staff::monitors
