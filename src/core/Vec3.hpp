// Frame-tagged 3-vectors and linear maps between frames: mixing SR2 and GSE does not compile.
#pragma once

#include <Eigen/Dense>

namespace staff::core {

// Frame tags (paper Sect. 5, ICD 9). Each carries its short name for messages.
namespace frame {
struct Scs {
  static constexpr const char* kName = "SCS";
};  // sensor axes, packet block order
struct Oss {
  static constexpr const char* kName = "OSS";
};  // orthogonal sensor system
struct Dss {
  static constexpr const char* kName = "DSS";
};  // data sensor system, Z ~ spin axis
struct Bbs {
  static constexpr const char* kName = "BBS";
};  // body build system
struct Srs {
  static constexpr const char* kName = "SRS";
};  // spin reference system (spinning)
struct Sr2 {
  static constexpr const char* kName = "SR2";
};  // despun, X towards the Sun side
struct Isr2 {
  static constexpr const char* kName = "ISR2";
};  // SR2 with Y and Z reversed
struct Gse {
  static constexpr const char* kName = "GSE";
};  // geocentric solar ecliptic
struct GeiJ2000 {
  static constexpr const char* kName = "GEI_J2000";
};  // mean equator/equinox J2000
struct GeiMod {
  static constexpr const char* kName = "GEI_MOD";
};  // mean equator/equinox of date
}  // namespace frame

// m v with the association of Eigen's Matrix3d * Vector3d on x86-64 and its other 2-double packet
// targets: rows 0 and 1 as one packet, (m(r,0) v0 + m(r,1) v1) + m(r,2) v2, and row 2 by its
// reduction, (m(2,1) v1 + m(2,2) v2) + m(2,0) v0. The same bits, written out so that it inlines:
// Eigen's product was an out-of-line call, 4 % of a staff calibration (tests/core, Vec3.Mul3*).
inline Eigen::Vector3d mul3(const Eigen::Matrix3d& m, const Eigen::Vector3d& v) {
  return Eigen::Vector3d(m(0, 0) * v(0) + m(0, 1) * v(1) + m(0, 2) * v(2),
                         m(1, 0) * v(0) + m(1, 1) * v(1) + m(1, 2) * v(2),
                         m(2, 1) * v(1) + m(2, 2) * v(2) + m(2, 0) * v(0));
}

template <class Frame>
struct Vec3 {
  Eigen::Vector3d v = Eigen::Vector3d::Zero();  // components in Frame

  Vec3() = default;
  explicit Vec3(const Eigen::Vector3d& value) : v(value) {}
  Vec3(double x, double y, double z) : v(x, y, z) {}

  double x() const { return v.x(); }
  double y() const { return v.y(); }
  double z() const { return v.z(); }
  double norm() const { return v.norm(); }

  Vec3 operator+(const Vec3& o) const { return Vec3(v + o.v); }
  Vec3 operator-(const Vec3& o) const { return Vec3(v - o.v); }
  Vec3 operator*(double s) const { return Vec3(v * s); }
};

// A linear map taking vectors of From to vectors of To: (x y z)_To = A_to_B (x y z)_From (paper
// Sect. 5). Most maps are proper rotations; SCS_to_OSS may be a general (non-orthogonal) matrix.
template <class To, class From>
class Transform {
 public:
  Transform() : m_(Eigen::Matrix3d::Identity()) {}
  explicit Transform(const Eigen::Matrix3d& m) : m_(m) {}

  static Transform identity() { return Transform(); }

  const Eigen::Matrix3d& matrix() const { return m_; }

  Vec3<To> operator*(const Vec3<From>& a) const { return Vec3<To>(mul3(m_, a.v)); }

  template <class Mid>
  Transform<To, Mid> operator*(const Transform<From, Mid>& inner) const {
    return Transform<To, Mid>(m_ * inner.matrix());
  }

  // The inverse map (transpose for proper rotations, general inverse otherwise).
  Transform<From, To> inverse() const {
    if (isProperRotation()) return Transform<From, To>(m_.transpose());
    return Transform<From, To>(m_.inverse());
  }

  // Orthonormal with determinant +1, to within `tol`.
  bool isProperRotation(double tol = 1e-12) const {
    return (m_ * m_.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <= tol &&
           std::abs(m_.determinant() - 1.0) <= tol;
  }

 private:
  Eigen::Matrix3d m_;  // row-major meaning: row i gives To component i from the From components
};

// Active rotation about Z by angle t (radians): Rz(t) = [[c, -s, 0], [s, c, 0], [0, 0, 1]] (ICD 9).
inline Eigen::Matrix3d rotationZ(double t) {
  const double c = std::cos(t), s = std::sin(t);
  Eigen::Matrix3d r;
  r << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0;
  return r;
}

}  // namespace staff::core
