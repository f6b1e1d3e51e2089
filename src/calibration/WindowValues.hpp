// The sums and correlations of one deconvolver window, laid out as the rows of an FFT block.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "calibration/WindowFit.hpp"

namespace staff::calibration {
class Calibration;
class SampleHistory;
}  // namespace staff::calibration

namespace staff::calibration {

// Rows of a block's results: rows[row * rowStride(windows) + w] for window k0 + w. a: 3d rows (cq),
// p: 3d x 3 (cq, basis b), moments: 3 x 3 (component, b), Gram: the 6 entries of the upper
// triangle.
constexpr int rowA(int cq) {
  return cq;
}
constexpr int rowP(int d, int cq, int b) {
  return 3 * d + cq * 3 + b;
}
constexpr int rowM(int d, int c, int b) {
  return 12 * d + c * 3 + b;
}
constexpr int gramIndex(int r, int col) {
  return r == 0 ? col : (r == 1 ? 2 + col : 5);
}
constexpr int rowG(int d, int r, int col) {
  return 12 * d + 9 + gramIndex(r, col);
}
constexpr int blockRows(int d) {
  return 12 * d + 15;
}

// Distance in doubles between two rows of an FFT block: at least `windows`, and 8 (one 64-byte
// line) past a multiple of 512 doubles (4 KiB). A window's gather reads one value of every row;
// rows a multiple of 4 KiB apart (plus a few octets, as 513 or 6145 windows gave) fall in one L1
// set and evicted each other at every window (perf: 85 % of the gather on that load).
constexpr std::size_t rowStride(int windows) {
  const std::size_t w = static_cast<std::size_t>(windows);
  return w <= 8 ? 8 : (w - 8 + 511) / 512 * 512 + 8;
}
static_assert(rowStride(513) == 520 && rowStride(6145) == 6152 && rowStride(520) == 520 &&
              rowStride(521) == 1032);

// Sums and correlations of one window k (Nshift d), in the rows above so that a block's window is
// gathered in one strided loop: a(c d + q) = sum_j g_c^(q)_j v_c, p(c d + q, b) = sum_j g_c^(q)_j
// inseg b_b (the fit basis b = 1, cos, sin), then the window-weighted fit sums.
struct WindowValues {
  explicit WindowValues(int nshift)
      : v(static_cast<std::size_t>(blockRows(nshift)), 0.0), d(nshift) {}
  WindowSums sums;
  std::vector<double> v;  // blockRows(d) values, rows as above
  int d = 1;              // Nshift
  double& a(int cq) { return v[static_cast<std::size_t>(rowA(cq))]; }
  double a(int cq) const { return v[static_cast<std::size_t>(rowA(cq))]; }
  double& p(int cq, int b) { return v[static_cast<std::size_t>(rowP(d, cq, b))]; }
  double p(int cq, int b) const { return v[static_cast<std::size_t>(rowP(d, cq, b))]; }
};

// Window k's values by direct dot products over the history: every row of the a and p quantities
// and the fit sums (weights u = the fit weight, or 1 for uniform fit weights) with the valid and
// phased counts; samples outside the segment contribute nothing. nb: fit basis size (3 spin tone,
// 1 mean, 0 none). The deconvolver's direct path, and the slow reference its FFT blocks are tested
// against. O(Nkern Nshift) per window.
void directWindowValues(const Calibration& calibration, const SampleHistory& history, int nb,
                        std::int64_t k, WindowValues& wv);

}  // namespace staff::calibration
