// The streaming deconvolver's sample history: the samples of one segment that windows still read.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "calibration/CalSample.hpp"
#include "core/QualityFlags.hpp"

namespace staff::calibration {

// The samples of the current segment from base() to length() - 1, by segment index, as parallel
// arrays (structure of arrays: volts per component, cos/sin of the fit phase, fit mask, period,
// phase, flags) and prefix counts of valid, phased and flagged samples. Not a ring: a buffer whose
// front is dropped in batches. dropBefore() erases the samples no longer needed once there are at
// least `threshold` of them, moving the kept part (about one FFT size) to the front; with a
// threshold of half the kept size that is about two moves per sample, and every array stays
// contiguous for the FFT fills and the direct dot products (a ring would split them in two).
// Size: the kept samples plus at most the threshold plus one packet (reserve() once). Not
// thread-safe.
class SampleHistory {
 public:
  SampleHistory() { reset(); }

  // Forgets the segment (base 0, length 0); keeps the reserved capacity.
  void reset();
  // Reserves room for `samples` samples in every array, so that growth never reallocates past it.
  void reserve(std::size_t samples);
  // Appends samples at the end of the segment.
  void append(std::span<const CalInputSample> in);
  // Drops the samples before segment index `keep` if at least `threshold` of them are held;
  // returns whether it did.
  bool dropBefore(std::int64_t keep, std::int64_t threshold);

  std::int64_t base() const { return base_; }      // segment index of element 0
  std::int64_t length() const { return length_; }  // samples received in the segment
  // Array position of segment index i (base() <= i < length()).
  std::size_t at(std::int64_t i) const { return static_cast<std::size_t>(i - base_); }

  // The arrays, indexed by at(i).
  const std::vector<double>& volts(int c) const { return volts_[static_cast<std::size_t>(c)]; }
  const std::vector<double>& cosines() const { return cos_; }
  const std::vector<double>& sines() const { return sin_; }
  const std::vector<double>& valid() const { return valid_; }
  const std::vector<double>& period() const { return period_; }
  const std::vector<double>& phase() const { return phase_; }
  const std::vector<core::QualityFlags>& flags() const { return flags_; }

  // Counts over segment indices [a, b), clamped to [0, length()); a must not be before base().
  std::int64_t validIn(std::int64_t a, std::int64_t b) const { return countIn(validPrefix_, a, b); }
  std::int64_t phasedIn(std::int64_t a, std::int64_t b) const {
    return countIn(phasedPrefix_, a, b);
  }
  std::int64_t badIn(std::int64_t a, std::int64_t b) const { return countIn(badPrefix_, a, b); }

 private:
  std::int64_t countIn(const std::vector<std::int64_t>& prefix, std::int64_t a,
                       std::int64_t b) const;

  std::int64_t base_ = 0;                     // segment index of element 0
  std::int64_t length_ = 0;                   // samples received in the segment
  std::array<std::vector<double>, 3> volts_;  // per component, volts
  std::vector<double> cos_, sin_;             // cos/sin of the fit phase, 0 where unknown
  std::vector<double> valid_;                 // 1 if the sample enters the fit (not slew/saturated)
  std::vector<double> period_;                // spin period, s (NaN unknown)
  std::vector<double> phase_;                 // fit phase, rad (NaN unknown)
  std::vector<core::QualityFlags> flags_;     // input flags
  // Prefix counts over the segment (prefix[i - base_] = count over samples < i), length() - base
  // + 1.
  std::vector<std::int64_t> validPrefix_, phasedPrefix_, badPrefix_;
};

}  // namespace staff::calibration
