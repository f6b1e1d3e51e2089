// Least-squares kernel design.
#include "calibration/LeastSquaresKernel.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "calibration/Fft.hpp"
#include "core/Error.hpp"

namespace staff::calibration {

using cd = std::complex<double>;

bool solveSymmetricToeplitz(const std::vector<double>& column,
                            std::vector<std::vector<double>>& rhs) {
  const std::size_t n = column.size();
  if (n == 0 || !(column[0] > 0.0)) return false;
  // Unit diagonal: T = column[0] (I + R), r[i] = column[i] / column[0].
  const double t0 = column[0];
  std::vector<double> r(n);
  for (std::size_t i = 0; i < n; ++i) r[i] = column[i] / t0;
  for (auto& b : rhs) {
    STAFF_ASSERT(b.size() == n, "a right-hand side of the matrix's size");
    for (double& v : b) v /= t0;
  }
  // y solves the Yule-Walker system of order k (T_k y = -r(1:k)); each x the system of order k.
  std::vector<double> y(n, 0.0), z(n, 0.0);
  std::vector<std::vector<double>> x(rhs.size(), std::vector<double>(n, 0.0));
  if (n > 1) y[0] = -r[1];
  for (std::size_t s = 0; s < rhs.size(); ++s) x[s][0] = rhs[s][0];
  double beta = 1.0, alpha = n > 1 ? -r[1] : 0.0;
  for (std::size_t k = 1; k < n; ++k) {
    beta *= 1.0 - alpha * alpha;
    if (!(beta > 0.0) || !std::isfinite(beta)) return false;
    for (std::size_t s = 0; s < rhs.size(); ++s) {
      // mu = (b_{k+1} - r(1:k)^T x(k:-1:1)) / beta; x = [x + mu y(k:-1:1); mu]
      double dot = 0.0;
      for (std::size_t i = 0; i < k; ++i) dot += r[i + 1] * x[s][k - 1 - i];
      const double mu = (rhs[s][k] - dot) / beta;
      for (std::size_t i = 0; i < k; ++i) x[s][i] += mu * y[k - 1 - i];
      x[s][k] = mu;
    }
    if (k + 1 < n) {
      // alpha = -(r_{k+1} + r(1:k)^T y(k:-1:1)) / beta; y = [y + alpha y(k:-1:1); alpha]
      double dot = 0.0;
      for (std::size_t i = 0; i < k; ++i) dot += r[i + 1] * y[k - 1 - i];
      alpha = -(r[k + 1] + dot) / beta;
      for (std::size_t i = 0; i < k; ++i) z[i] = y[i] + alpha * y[k - 1 - i];
      for (std::size_t i = 0; i < k; ++i) y[i] = z[i];
      y[k] = alpha;
    }
  }
  for (std::size_t s = 0; s < rhs.size(); ++s) rhs[s] = std::move(x[s]);
  return true;
}

namespace {

// sum_j g_j e^{i w (j - c)} by a phasor recurrence re-anchored every 256 taps.
cd tapResponse(const std::vector<double>& g, int c, double w) {
  cd sum = 0.0, z;
  const cd step = std::polar(1.0, w);
  for (std::size_t j = 0; j < g.size(); ++j) {
    if (j % 256 == 0) z = std::polar(1.0, w * (static_cast<double>(j) - c));
    sum += g[j] * z;
    z *= step;
  }
  return sum;
}

// The grid's weights W_k and targets D_k at f_k = k fs / M, k = 0 .. M/2.
struct Grid {
  int m = 0;
  std::vector<double> weight;
  std::vector<cd> target;
  std::vector<cd> alpha;
};

Grid makeGrid(const CalibrationParams& p, double fs, const std::function<cd(double)>& alphaAt,
              double transitionWeight) {
  const LeastSquaresDesign& ls = p.leastSquares;
  Grid g;
  g.m = ls.gridDensity * p.nkern;
  const int bins = g.m / 2 + 1;
  g.weight.assign(static_cast<std::size_t>(bins), 0.0);
  g.target.assign(static_cast<std::size_t>(bins), 0.0);
  g.alpha.resize(static_cast<std::size_t>(bins));
  const double fMax = p.fMaxFor(fs), fPass = ls.passBandStartHz, fCut = p.fCutHz;
  const double fEnd = ls.passBandEndFor(fMax, fs);
  const double stopLow = ls.stopBandWeight * std::norm(alphaAt(fPass));
  const double stopHigh = ls.stopBandWeight * std::norm(alphaAt(fMax));
  for (int k = 0; k < bins; ++k) {
    const double f = k * fs / g.m;
    const cd a = alphaAt(f);
    g.alpha[k] = a;
    if (f <= fCut) {
      g.weight[k] = stopLow;  // D = 0
    } else if (f > fMax) {
      g.weight[k] = stopHigh;
    } else if (f < fPass) {
      // Transition: a raised cosine from 0 at f_cut to 1 at f_pass, times 1/alpha.
      const double taper = 0.5 - 0.5 * std::cos(std::numbers::pi * (f - fCut) / (fPass - fCut));
      g.weight[k] = transitionWeight * std::norm(a);
      g.target[k] = taper / a;
    } else {
      g.weight[k] =
          (f <= fEnd ? 1.0 : transitionWeight) * std::norm(a);  // |G alpha - 1|^2: relative
      g.target[k] = 1.0 / a;
    }
  }
  return g;
}

}  // namespace

std::vector<std::vector<double>> designLeastSquaresKernels(const CalibrationParams& p, double fs,
                                                           const std::function<cd(double)>& alphaAt,
                                                           const std::string& prefix) {
  const int n = p.nkern;
  double transitionWeight = p.leastSquares.transitionWeight;
  for (int attempt = 0;; ++attempt) {
    const Grid g = makeGrid(p, fs, alphaAt, transitionWeight);
    const int m = g.m, bins = m / 2 + 1;
    RealFft fft(m);
    AlignedBuffer<cd> spec(static_cast<std::size_t>(bins));
    AlignedBuffer<double> time(static_cast<std::size_t>(m));
    // Normal equations Q g = b over the whole circle (negative frequencies the conjugates):
    // Q_jl = q(j - l), q(t) = sum_k W_k cos(2 pi k t / M): the c2r transform of W;
    // b_j = sum_k W_k Re(D_k e^{-2 pi i k (j - c) / M}): the c2r transform of W conj(D) at j - c.
    for (int k = 0; k < bins; ++k) spec[k] = g.weight[k];
    fft.inverse(spec.data(), time.data());
    std::vector<double> column(time.data(), time.data() + n);
    for (int k = 0; k < bins; ++k) spec[k] = g.weight[k] * std::conj(g.target[k]);
    fft.inverse(spec.data(), time.data());
    std::vector<std::vector<double>> taps(static_cast<std::size_t>(p.nshift),
                                          std::vector<double>(n));
    for (int i = 0; i < p.nshift; ++i) {
      const int c = p.firstKept() + i;
      for (int j = 0; j < n; ++j)
        taps[i][j] = time[static_cast<std::size_t>(((j - c) % m + m) % m)];
    }
    if (!solveSymmetricToeplitz(column, taps))
      throw core::ConfigError(
          prefix + ".least_squares", "the least-squares system is not positive definite",
          "raise stop_band_weight and transition_weight, or use the staff preset's values");
    // The transition band's bound |G| <= |1/alpha|, checked at 4 points per grid interval (the
    // grid alone left 1e-4 above 1 between its points on some tables).
    double worst = 0.0;
    const double fPass = p.leastSquares.passBandStartHz, step = fs / m / 4.0;
    for (int i = 0; i < p.nshift; ++i) {
      const int c = p.firstKept() + i;
      for (double f = p.fCutHz + step; f < fPass; f += step) {
        worst = std::max(
            worst, std::abs(tapResponse(taps[i], c, 2.0 * std::numbers::pi * f / fs) * alphaAt(f)));
      }
    }
    if (worst <= 1.0) return taps;
    if (attempt == 4)
      throw core::ConfigError(
          prefix + ".least_squares.transition_weight",
          "the designed kernel amplifies the transition band above 1/alpha (|G alpha| = " +
              std::to_string(worst) + ")",
          "raise transition_weight or lower pass_band_start_hz towards f_cut_hz");
    transitionWeight *= 10.0;
  }
}

}  // namespace staff::calibration
