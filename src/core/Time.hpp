// Time: TT2000 nanoseconds (the project's sample time), CCSDS CUC time codes, UTC text, sample
// clocks.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace staff::core {

// Nanoseconds of TT since J2000.0 (2000-01-01T12:00:00 TT), as in CDF TT2000.
using Tt2000Ns = std::int64_t;

inline constexpr std::int64_t kNsPerSecond = 1'000'000'000;
// TAI time elapsed from 1958-01-01T00:00:00 TAI to J2000.0 TT: 1325419167.816 s (ICD 3, issue 2).
inline constexpr std::int64_t kTaiSince1958AtTt2000EpochNs = 1'325'419'167'816'000'000;

// CCSDS unsegmented time code, 4 octets coarse (TAI seconds since 1958) + 2 octets fine (2^-16 s).
struct CucTime {
  std::uint32_t coarse = 0;
  std::uint16_t fine = 0;
  friend bool operator==(const CucTime&, const CucTime&) = default;
};

// CUC to TT2000: the fine field is converted to the nearest nanosecond (ties away from zero).
Tt2000Ns cucToTt2000(CucTime cuc);
// TT2000 to the nearest CUC value; nullopt when the time is outside the CUC range (1958 to 2094).
std::optional<CucTime> tt2000ToCuc(Tt2000Ns t);

// Terrestrial Time as a two-part Julian date, for ERFA (jd1 + jd2, jd1 = 2451545.0).
struct JulianDateTt {
  double jd1 = 2451545.0;
  double jd2 = 0.0;
};
JulianDateTt tt2000ToJulianDateTt(Tt2000Ns t);

// UTC text "YYYY-MM-DDThh:mm:ss[.fffffffff][Z]" to TT2000, leap seconds from ERFA (eraDat).
// Years 1972 to 2100 only (integral TAI-UTC); nullopt for text that is not such a time.
std::optional<Tt2000Ns> parseUtcIso(std::string_view text);
// TT2000 to UTC text with `decimals` (0..9) fractional digits and a trailing 'Z'.
std::string formatUtcIso(Tt2000Ns t, int decimals = 9);

// TT2000 to UTC for every sample of a stream at the cost of one ERFA conversion per second: the
// conversion is cached per whole TAI second (TAI - UTC is a whole number of seconds since 1972, so
// a TAI second is one UTC second, 23:59:60 included). Stores the last second converted. Not
// thread-safe: one per writer.
class UtcConverter {
 public:
  // Unix time (POSIX: nanoseconds since 1970-01-01T00:00:00 UTC, leap seconds not counted), as
  // numpy's datetime64 and CF's "standard" calendar count it. The instants of a leap second
  // (23:59:60.x) have no Unix time: they are given 23:59:59.999999999, so that the result never
  // decreases (it is constant during the leap second).
  std::int64_t unixNs(Tt2000Ns t);
  // "YYYY-MM-DDThh:mm:ss.fffffffffZ" appended to `out`: the text of formatUtcIso(t, 9), 23:59:60
  // included.
  void appendIso(Tt2000Ns t, std::string& out);

 private:
  void load(Tt2000Ns t);  // makes the cache the TAI second of t; nsInSecond_ its offset in it

  std::int64_t taiSecond_ = 0;   // the cached TAI second (seconds since 1958-01-01 TAI)
  Tt2000Ns secondStart_ = 0;     // its first nanosecond in TT2000
  bool valid_ = false;           // taiSecond_ holds a conversion
  std::int64_t unixSecond_ = 0;  // its POSIX second (23:59:59 for a leap second)
  bool leap_ = false;            // it is 23:59:60
  char text_[20] = {};           // "YYYY-MM-DDThh:mm:ss"
  std::int64_t nsInSecond_ = 0;  // of the last t given
};

// The time of sample k of a uniformly sampled run that starts at t0 with an integral rate in Hz.
// Times are exact rationals (t0 + k * 1e9 / rate ns); accessors round only at the end.
class SampleClock {
 public:
  SampleClock() = default;
  SampleClock(Tt2000Ns t0, std::int64_t rateHz);

  Tt2000Ns t0() const { return t0_; }
  std::int64_t rateHz() const { return rateHz_; }
  double periodS() const { return 1.0 / static_cast<double>(rateHz_); }
  // Nearest nanosecond of sample k (k may be negative).
  Tt2000Ns timeNs(std::int64_t k) const;
  // Seconds from `ref` to sample k. Exact up to the rounding of the (small) result to double.
  double secondsFrom(Tt2000Ns ref, std::int64_t k) const;
  // Sample index whose time is nearest to t.
  std::int64_t nearestIndex(Tt2000Ns t) const;

 private:
  Tt2000Ns t0_ = 0;          // time of sample 0
  std::int64_t rateHz_ = 1;  // samples per second, > 0
};

// Walks samples k0, k0 + 1, ... of a SampleClock with integer steps instead of a 128-bit division
// per sample: timeNs() and secondsFrom() return the same bits as SampleClock::timeNs(k) and
// SampleClock::secondsFrom(ref, k) of the current k (tests/core: SampleCursor.*). For
// 0 <= k0 and k below 9e9 (sample indices within a packet or segment; asserted).
class SampleCursor {
 public:
  SampleCursor() = default;
  SampleCursor(const SampleClock& clock, std::int64_t k0);

  std::int64_t index() const { return k_; }
  Tt2000Ns timeNs() const { return t0_ + whole_ + (frac_ >= roundUpFrom_ ? 1 : 0); }
  double secondsFrom(Tt2000Ns ref) const {
    return (static_cast<double>(t0_ - ref + whole_) + static_cast<double>(frac_) / rate_) * 1e-9;
  }
  void next() {
    ++k_;
    whole_ += stepWhole_;
    frac_ += stepFrac_;
    if (frac_ >= rateHz_) {
      frac_ -= rateHz_;
      ++whole_;
    }
  }

 private:
  Tt2000Ns t0_ = 0;
  std::int64_t rateHz_ = 1;
  double rate_ = 1.0;
  std::int64_t k_ = 0;
  std::int64_t whole_ = 0;                     // floor(k 1e9 / rate)
  std::int64_t frac_ = 0;                      // k 1e9 - whole * rate, in [0, rate)
  std::int64_t stepWhole_ = 0, stepFrac_ = 0;  // 1e9 / rate, 1e9 % rate
  std::int64_t roundUpFrom_ = 0;  // frac from which the nearest nanosecond is whole + 1
};

}  // namespace staff::core
