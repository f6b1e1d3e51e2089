// Time conversions. Leap seconds come from ERFA (eraDat); all arithmetic is integral nanoseconds.
#include "core/Time.hpp"

#include <erfa.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>

#include "core/Error.hpp"

namespace staff::core {
namespace {

__extension__ typedef __int128 i128;  // exact products of sample index and 1e9

// Division rounding to nearest, ties away from zero, for a positive divisor.
i128 divRound(i128 num, i128 den) {
  return num >= 0 ? (num + den / 2) / den : -((-num + den / 2) / den);
}
// Floor division for a positive divisor.
i128 divFloor(i128 num, i128 den) {
  i128 q = num / den;
  if ((num % den) != 0 && num < 0) --q;
  return q;
}

// Days from 1958-01-01 to the civil date (proleptic Gregorian), from the days-from-civil algorithm.
std::int64_t daysFrom1958(int y, int m, int d) {
  y -= m <= 2 ? 1 : 0;
  const std::int64_t era = (y >= 0 ? y : y - 399) / 400;
  const std::int64_t yoe = y - era * 400;
  const std::int64_t doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const std::int64_t doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  const std::int64_t daysFrom1970 = era * 146097 + doe - 719468;
  return daysFrom1970 + 4383;  // 1958-01-01 is 4383 days before 1970-01-01
}

bool parseInt(std::string_view s, int& out) {
  if (s.empty()) return false;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && p == s.data() + s.size();
}

}  // namespace

Tt2000Ns cucToTt2000(CucTime cuc) {
  const std::int64_t fineNs = (static_cast<std::int64_t>(cuc.fine) * kNsPerSecond + 32768) / 65536;
  return static_cast<std::int64_t>(cuc.coarse) * kNsPerSecond + fineNs -
         kTaiSince1958AtTt2000EpochNs;
}

std::optional<CucTime> tt2000ToCuc(Tt2000Ns t) {
  const i128 taiNs = static_cast<i128>(t) + kTaiSince1958AtTt2000EpochNs;
  if (taiNs < 0) return std::nullopt;
  i128 coarse = taiNs / kNsPerSecond;
  i128 fine = divRound((taiNs % kNsPerSecond) * 65536, kNsPerSecond);
  if (fine == 65536) {
    fine = 0;
    ++coarse;
  }
  if (coarse > 0xFFFFFFFF) return std::nullopt;
  return CucTime{static_cast<std::uint32_t>(coarse), static_cast<std::uint16_t>(fine)};
}

JulianDateTt tt2000ToJulianDateTt(Tt2000Ns t) {
  // Whole days and the remaining fraction keep full precision in jd2.
  const std::int64_t nsPerDay = 86400 * kNsPerSecond;
  const std::int64_t days = static_cast<std::int64_t>(divFloor(t, nsPerDay));
  const std::int64_t rem = t - days * nsPerDay;
  return JulianDateTt{2451545.0 + static_cast<double>(days),
                      static_cast<double>(rem) / static_cast<double>(nsPerDay)};
}

std::optional<Tt2000Ns> parseUtcIso(std::string_view s) {
  if (!s.empty() && (s.back() == 'Z' || s.back() == 'z')) s.remove_suffix(1);
  // YYYY-MM-DDThh:mm:ss[.f...]
  if (s.size() < 19 || s[4] != '-' || s[7] != '-' || (s[10] != 'T' && s[10] != ' ') ||
      s[13] != ':' || s[16] != ':')
    return std::nullopt;
  int y = 0, mo = 0, d = 0, h = 0, mi = 0, sec = 0;
  if (!parseInt(s.substr(0, 4), y) || !parseInt(s.substr(5, 2), mo) ||
      !parseInt(s.substr(8, 2), d) || !parseInt(s.substr(11, 2), h) ||
      !parseInt(s.substr(14, 2), mi) || !parseInt(s.substr(17, 2), sec))
    return std::nullopt;
  std::int64_t fracNs = 0;
  if (s.size() > 19) {
    if (s[19] != '.' || s.size() == 20 || s.size() > 29) return std::nullopt;
    std::int64_t scale = 100'000'000;
    for (std::size_t i = 20; i < s.size(); ++i) {
      if (s[i] < '0' || s[i] > '9') return std::nullopt;
      fracNs += (s[i] - '0') * scale;
      scale /= 10;
    }
  }
  if (y < 1972 || y > 2100 || mo < 1 || mo > 12 || d < 1 || d > 31 || h > 23 || mi > 59 || sec > 60)
    return std::nullopt;
  double deltaAt = 0.0;
  // eraDat: TAI-UTC for the date; status 1 means "dubious year" (beyond the table), still usable.
  const int status = eraDat(y, mo, d, 0.0, &deltaAt);
  if (status < 0) return std::nullopt;
  double jd1 = 0, jd2 = 0;
  if (eraCal2jd(y, mo, d, &jd1, &jd2) != 0) return std::nullopt;
  // A leap second (sec == 60) is only valid on a day that ends with one.
  if (sec == 60) {
    double nextDeltaAt = 0.0;
    int ny = 0, nm = 0, nd = 0;
    double fd = 0;
    eraJd2cal(jd1, jd2 + 1.0, &ny, &nm, &nd, &fd);
    eraDat(ny, nm, nd, 0.0, &nextDeltaAt);
    if (nextDeltaAt <= deltaAt || h != 23 || mi != 59) return std::nullopt;
  }
  const std::int64_t days = daysFrom1958(y, mo, d);
  const std::int64_t secOfDay = h * 3600 + mi * 60 + sec;
  const i128 taiNs =
      (static_cast<i128>(days) * 86400 + secOfDay + static_cast<std::int64_t>(deltaAt)) *
          kNsPerSecond +
      fracNs;
  return static_cast<Tt2000Ns>(taiNs - kTaiSince1958AtTt2000EpochNs);
}

std::string formatUtcIso(Tt2000Ns t, int decimals) {
  STAFF_ASSERT(decimals >= 0 && decimals <= 9, "decimals must be 0..9");
  // TAI two-part JD from integral ns, then ERFA's TAI->UTC and leap-second-aware formatting.
  const i128 taiNs = static_cast<i128>(t) + kTaiSince1958AtTt2000EpochNs;
  const i128 nsPerDay = static_cast<i128>(86400) * kNsPerSecond;
  const i128 days = divFloor(taiNs, nsPerDay);
  const i128 rem = taiNs - days * nsPerDay;
  const double tai1 = 2436204.5 + static_cast<double>(days);  // JD of 1958-01-01T00:00
  const double tai2 = static_cast<double>(rem) / static_cast<double>(nsPerDay);
  double utc1 = 0, utc2 = 0;
  eraTaiutc(tai1, tai2, &utc1, &utc2);
  int y = 0, mo = 0, d = 0;
  std::array<int, 4> hmsf{};
  eraD2dtf("UTC", decimals, utc1, utc2, &y, &mo, &d, hmsf.data());
  char buf[64];
  if (decimals == 0) {
    std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02dZ", y, mo, d, hmsf[0], hmsf[1],
                  hmsf[2]);
  } else {
    std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%0*dZ", y, mo, d, hmsf[0],
                  hmsf[1], hmsf[2], decimals, hmsf[3]);
  }
  return buf;
}

void UtcConverter::load(Tt2000Ns t) {
  // Within the cached second: the offset without a 128-bit division (per sample of a product).
  if (valid_ && t >= secondStart_ &&
      static_cast<std::uint64_t>(t) - static_cast<std::uint64_t>(secondStart_) <
          static_cast<std::uint64_t>(kNsPerSecond)) {
    nsInSecond_ = t - secondStart_;
    return;
  }
  const i128 taiNs = static_cast<i128>(t) + kTaiSince1958AtTt2000EpochNs;
  const auto sec = static_cast<std::int64_t>(divFloor(taiNs, kNsPerSecond));
  nsInSecond_ = static_cast<std::int64_t>(taiNs - static_cast<i128>(sec) * kNsPerSecond);
  if (valid_ && sec == taiSecond_) return;
  // The whole second through ERFA (formatUtcIso), then its fields: "YYYY-MM-DDThh:mm:ssZ".
  const std::string text = formatUtcIso(
      static_cast<Tt2000Ns>(static_cast<i128>(sec) * kNsPerSecond - kTaiSince1958AtTt2000EpochNs),
      0);
  int y = 0, mo = 0, d = 0, h = 0, mi = 0, s = 0;
  STAFF_ASSERT(text.size() == 20 && parseInt(std::string_view(text).substr(0, 4), y) &&
                   parseInt(std::string_view(text).substr(5, 2), mo) &&
                   parseInt(std::string_view(text).substr(8, 2), d) &&
                   parseInt(std::string_view(text).substr(11, 2), h) &&
                   parseInt(std::string_view(text).substr(14, 2), mi) &&
                   parseInt(std::string_view(text).substr(17, 2), s),
               "formatUtcIso gave unexpected text");
  std::copy(text.begin(), text.begin() + 19, text_);
  text_[19] = '\0';
  leap_ = s == 60;
  unixSecond_ = (daysFrom1958(y, mo, d) - 4383) * 86400 + h * 3600 + mi * 60 + (leap_ ? 59 : s);
  taiSecond_ = sec;
  secondStart_ =
      static_cast<Tt2000Ns>(static_cast<i128>(sec) * kNsPerSecond - kTaiSince1958AtTt2000EpochNs);
  valid_ = true;
}

std::int64_t UtcConverter::unixNs(Tt2000Ns t) {
  load(t);
  return unixSecond_ * kNsPerSecond + (leap_ ? kNsPerSecond - 1 : nsInSecond_);
}

void UtcConverter::appendIso(Tt2000Ns t, std::string& out) {
  load(t);
  char frac[11] = {'.', '0', '0', '0', '0', '0', '0', '0', '0', '0', 'Z'};
  for (std::int64_t v = nsInSecond_, i = 9; i >= 1; --i, v /= 10)
    frac[i] = static_cast<char>('0' + v % 10);
  out.append(text_, 19);
  out.append(frac, 11);
}

SampleClock::SampleClock(Tt2000Ns t0, std::int64_t rateHz) : t0_(t0), rateHz_(rateHz) {
  STAFF_ASSERT(rateHz > 0, "sample rate must be positive");
}

Tt2000Ns SampleClock::timeNs(std::int64_t k) const {
  return t0_ + static_cast<std::int64_t>(divRound(static_cast<i128>(k) * kNsPerSecond, rateHz_));
}

double SampleClock::secondsFrom(Tt2000Ns ref, std::int64_t k) const {
  const i128 num = static_cast<i128>(k) * kNsPerSecond;
  const i128 whole = divFloor(num, rateHz_);
  const i128 frac = num - whole * rateHz_;  // 0 <= frac < rate
  const i128 ns = static_cast<i128>(t0_) - ref + whole;
  return (static_cast<double>(ns) + static_cast<double>(frac) / static_cast<double>(rateHz_)) *
         1e-9;
}

SampleCursor::SampleCursor(const SampleClock& clock, std::int64_t k0)
    : t0_(clock.t0()),
      rateHz_(clock.rateHz()),
      rate_(static_cast<double>(clock.rateHz())),
      k_(k0),
      stepWhole_(kNsPerSecond / clock.rateHz()),
      stepFrac_(kNsPerSecond % clock.rateHz()) {
  STAFF_ASSERT(k0 >= 0 && k0 < 9'000'000'000LL, "a cursor from a sample index in [0, 9e9)");
  const i128 num = static_cast<i128>(k0) * kNsPerSecond;
  whole_ = static_cast<std::int64_t>(num / rateHz_);
  frac_ = static_cast<std::int64_t>(num - static_cast<i128>(whole_) * rateHz_);
  // divRound for num >= 0: (num + rate / 2) / rate = whole + (frac + rate / 2 >= rate).
  roundUpFrom_ = rateHz_ - rateHz_ / 2;
}

std::int64_t SampleClock::nearestIndex(Tt2000Ns t) const {
  return static_cast<std::int64_t>(divRound((static_cast<i128>(t) - t0_) * rateHz_, kNsPerSecond));
}

}  // namespace staff::core
