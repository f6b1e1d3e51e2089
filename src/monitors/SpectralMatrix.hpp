// SpectralMatrix: the 3x3 Hermitian magnetic spectral matrix per time-frequency cell of the
// calibrated SR2 waveform (paper 8.2; the input of the SVD analysis of Santolik et al. 2003).
#pragma once

#include <Eigen/Dense>
#include <array>
#include <complex>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "calibration/Fft.hpp"
#include "calibration/Window.hpp"
#include "core/QualityFlags.hpp"
#include "core/Time.hpp"
#include "monitors/MonitorTypes.hpp"

namespace staff::monitors {

struct SpectralMatrixConfig {
  double sampleRateHz = 25.0;  // of the SR2 waveform (25 NBR, 450 HBR)
  int nfft = 256;              // FFT length, even, >= 16: resolution sampleRateHz / nfft
  // Weighting of each FFT segment; the default periodic Hann is the spectra topic's (WelchPsd).
  calibration::WindowConfig window{.kind = calibration::WindowKind::kHann};
  double overlap = 0.5;  // of consecutive FFT segments, fraction of nfft in [0, 0.9]
  int averages = 8;      // FFT segments per cell (the cell advances by averages x hop samples)
  int minAverages = 6;   // valid segments a cell needs to be valid, 1..averages
  // A sample with one of these flags (or a NaN component) makes its segments invalid: the spin
  // tone was not removed there (the spectra topic's rule, docs/topics.md).
  core::QualityFlags rejectFlags = core::kNoSpinFit | core::kNoSpinModel;

  int hop() const;  // nfft - round(overlap nfft), >= 1
  // Throws core::ConfigError naming `prefix`.field and the fix.
  void validate(const std::string& prefix = "monitors.spectral_matrix") const;
};

// Per FFT segment (length nfft, every hop samples): each component's segment minus its mean, times
// the window w, transformed (X_k, e^{-2 pi i k n / nfft}); per cell the valid segments' outer
// products are averaged, with WelchPsd's one-sided density normalisation:
//   S_k = c_k / (fs sum_n w_n^2 M_valid) sum_segments X_k X_k^H,  c_k = 1 at DC and Nyquist, else
//   2,
// so S_k,ij = <B_i B_j*> in nT^2/Hz and trace(S_k) is the sum of the three components' PSDs that
// WelchPsd gives for the same segments (tests/monitors/SpectralMatrix_test.cpp).
// Im(S_xy) > 0 for a field turning from +x towards +y (counter-clockwise about +z).
//
// Stores: the current segment of nfft samples (values, validity, times), the running sums of the
// cell's outer products (nfft/2 + 1 Hermitian 3x3), the finished cell; all sized at construction.
// A time jump of more than half a sample period between consecutive samples (a gap) restarts the
// segment and drops the partial cell (counted). Latency: a cell is out when its last sample is in.
// Not thread-safe.
class SpectralMatrix {
 public:
  explicit SpectralMatrix(const SpectralMatrixConfig& config);

  struct Cell {
    core::Tt2000Ns start = 0;  // first sample of the first segment
    core::Tt2000Ns end = 0;    // last sample of the last segment + one sample period
    int segments = 0;          // segment positions in the cell (= averages)
    int validSegments = 0;     // averaged
    bool valid = false;        // validSegments >= minAverages
    std::span<const Eigen::Matrix3cd> matrices;  // nfft/2 + 1, bin k at k fs / nfft; zero if !valid
    double binHz = 0.0;                          // fs / nfft
  };

  struct Result {
    std::size_t consumed = 0;  // samples taken from the input
    bool cellReady = false;    // a cell finished with the last sample taken: read cell()
  };

  // Takes samples until the input is used up or a cell finishes (then cellReady; call again with
  // the rest). Samples must be in time order.
  Result process(std::span<const Sr2Sample> in);
  // The last finished cell (valid until the next process() or reset()).
  const Cell& cell() const { return cell_; }

  // Forgets the partial segment and cell (a data segment boundary).
  void reset();

  int bins() const { return nfft_ / 2 + 1; }
  const SpectralMatrixConfig& config() const { return config_; }
  std::uint64_t cellsOut() const { return cellsOut_; }
  std::uint64_t invalidCells() const { return invalidCells_; }
  std::uint64_t discontinuities() const { return discontinuities_; }  // time jumps seen
  std::uint64_t droppedCells() const { return droppedCells_; }        // partial cells dropped

 private:
  void restart();
  void transformSegment();
  void finishCell();

  SpectralMatrixConfig config_;                // validated settings
  int nfft_ = 0, hop_ = 0;                     // segment length and advance
  double periodNs_ = 0.0;                      // sample period in ns
  calibration::RealFft fft_;                   // nfft real-to-complex
  std::vector<double> window_;                 // w, nfft
  double windowPower_ = 0.0;                   // sum of w^2
  std::array<std::vector<double>, 3> buffer_;  // current segment per component, filled to fill_
  std::vector<std::uint8_t> bad_;              // per buffered sample: 1 = invalid
  std::vector<core::Tt2000Ns> times_;          // per buffered sample
  int fill_ = 0;                               // samples in the buffers
  int badCount_ = 0;                           // invalid samples in the buffers
  bool haveLast_ = false;                      // lastTime_ holds the previous sample's time
  core::Tt2000Ns lastTime_ = 0;
  std::vector<Eigen::Matrix3cd> sum_;  // sum of X X^H over the cell's valid segments, bins()
  std::vector<Eigen::Matrix3cd> out_;  // the finished cell's matrices, bins()
  int segmentsInCell_ = 0, validInCell_ = 0;
  core::Tt2000Ns cellStart_ = 0;           // start of the current cell
  Cell cell_;                              // the last finished cell
  calibration::AlignedBuffer<double> in_;  // FFT input, nfft
  std::array<calibration::AlignedBuffer<std::complex<double>>, 3> spec_;  // FFT outputs, bins()
  std::uint64_t cellsOut_ = 0, invalidCells_ = 0, discontinuities_ = 0, droppedCells_ = 0;
};

}  // namespace staff::monitors
