// Round trip of the on-board encoder semantics (ICD 4): decode(encode(x)) equals the encoder's
// reconstruction bit for bit, with flags exactly where the encoder sat at a delta limit.
#include "telemetry/PacketEncoder.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "telemetry/PacketDecoder.hpp"

namespace staff::telemetry {
namespace {

using namespace core;
using Signal = std::array<std::vector<std::uint16_t>, 3>;

std::uint16_t clip(double v) {
  return static_cast<std::uint16_t>(std::clamp(std::lround(v), 0L, 65535L));
}

void expectRoundTrip(const Signal& x, Compression c, int q) {
  ScienceHeader h;
  h.apid = 0x201;
  h.spacecraft = 2;
  h.rate = BitRate::kHbr;
  h.compression = c;
  h.shift = static_cast<std::uint8_t>(q);
  h.t0 = 123'456'789'000;
  std::array<ComponentReconstruction, 3> rec;
  const auto bytes = encodeSciencePacket(h, {x[0], x[1], x[2]}, &rec);
  PacketDecoder d(ApidMap::defaults());
  const DecodeStatus st = d.decode(bytes);
  ASSERT_TRUE(st.ok) << rejectReasonName(st.reason);
  EXPECT_FALSE(st.nonzeroPadding);
  const SciencePacket& p = d.science();
  ASSERT_EQ(p.n, x[0].size());
  constexpr QualityFlags kSlew[3] = {kSlewLimitedX, kSlewLimitedY, kSlewLimitedZ};
  constexpr QualityFlags kSat[3] = {kAdcSaturatedX, kAdcSaturatedY, kAdcSaturatedZ};
  for (int comp = 0; comp < 3; ++comp) {
    ASSERT_EQ(p.counts[comp], rec[comp].counts) << "component " << comp;
    for (std::size_t k = 0; k < x[comp].size(); ++k) {
      const bool slew = (p.flags[k] & kSlew[comp]) != 0;
      ASSERT_EQ(slew, static_cast<bool>(rec[comp].slewLimited[k]))
          << "component " << comp << " sample " << k;
      const bool sat = rec[comp].counts[k] == 0 || rec[comp].counts[k] == 65535;
      ASSERT_EQ((p.flags[k] & kSat[comp]) != 0, sat);
      if (c == Compression::kRaw16 || !rec[comp].slewLimited[k]) {
        // Where the encoder could follow, the reconstruction is exact for unit deltas and within
        // one coarse unit otherwise (half a unit from rounding, up to a unit next to a rail).
        const int tol = (c == Compression::kCoarseDelta12) ? (1 << q) - 1 : 0;
        ASSERT_LE(std::abs(int(rec[comp].counts[k]) - int(x[comp][k])), tol);
      }
    }
  }
}

Signal randomWalk(std::mt19937& rng, int n, int step) {
  Signal s;
  std::uniform_int_distribution<int> d(-step, step);
  for (auto& comp : s) {
    int v = 32768;
    for (int k = 0; k < n; ++k) {
      v = std::clamp(v + d(rng), 0, 65535);
      comp.push_back(static_cast<std::uint16_t>(v));
    }
  }
  return s;
}

TEST(PacketEncoder, RandomSignalsAllModes) {
  std::mt19937 rng(20260101);
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 1 + static_cast<int>(rng() % kMaxSamplesPerPacket);
    const Signal s = randomWalk(rng, n, trial % 2 ? 3000 : 500);
    expectRoundTrip(s, Compression::kDelta12, 0);
    expectRoundTrip(s, Compression::kCoarseDelta12, 1 + trial % 4);
    expectRoundTrip(s, Compression::kRaw16, 0);
  }
}

TEST(PacketEncoder, AdversarialSignals) {
  const int n = 4096;
  std::vector<Signal> cases;
  Signal steps, sine, ramp, rails, alternating;
  for (int k = 0; k < n; ++k) {
    const double t = k / 450.0;
    steps[0].push_back(k % 700 < 350 ? 0 : 65535);  // full-scale steps
    steps[1].push_back(k % 64 < 32 ? 30000 : 34000);
    steps[2].push_back(32768);
    sine[0].push_back(
        clip(32767.5 + 32767.5 * std::sin(2 * std::numbers::pi * 3.0 * t)));  // full scale
    sine[1].push_back(
        clip(32767.5 + 32767.5 * std::sin(2 * std::numbers::pi * 50.0 * t)));  // slews
    sine[2].push_back(
        clip(32767.5 + 40000.0 * std::sin(2 * std::numbers::pi * 0.25 * t)));  // clips
    ramp[0].push_back(clip(k * 2047.0 + 0.0));      // exactly at the limit, then the rail
    ramp[1].push_back(clip(65535.0 - k * 2048.0));  // beyond the negative limit
    ramp[2].push_back(clip(k * 8191.0 * ((k / 8) % 2 ? -1 : 1) + 32768));
    rails[0].push_back(65535);
    rails[1].push_back(0);
    rails[2].push_back(
        static_cast<std::uint16_t>(k % 2 ? 65535 : 65533));  // near-rail rounding, q > 0
    alternating[0].push_back(static_cast<std::uint16_t>(k % 2 ? 0 : 65535));
    alternating[1].push_back(static_cast<std::uint16_t>(k % 2 ? 2047 : 0));
    alternating[2].push_back(static_cast<std::uint16_t>(k % 2 ? 65535 : 65535 - 2048));
  }
  for (const Signal* s : {&steps, &sine, &ramp, &rails, &alternating}) {
    expectRoundTrip(*s, Compression::kDelta12, 0);
    for (int q = 1; q <= 4; ++q) expectRoundTrip(*s, Compression::kCoarseDelta12, q);
    expectRoundTrip(*s, Compression::kRaw16, 0);
  }
}

TEST(PacketEncoder, SlewLimitedSamplesAreWhereTheEncoderCouldNotFollow) {
  // A step of 10000 counts: the 12-bit encoder needs five deltas at +2047 to catch up.
  Signal s;
  for (auto& c : s) c = {1000, 11000, 11000, 11000, 11000, 11000, 11000, 11000};
  std::array<ComponentReconstruction, 3> rec;
  ScienceHeader h;
  h.apid = 0x101;
  encodeSciencePacket(h, {s[0], s[1], s[2]}, &rec);
  EXPECT_EQ(rec[0].counts,
            (std::vector<std::uint16_t>{1000, 3047, 5094, 7141, 9188, 11000, 11000, 11000}));
  EXPECT_EQ(rec[0].slewLimited,
            (std::vector<bool>{false, true, true, true, true, false, false, false}));
}

TEST(PacketEncoder, CoarseRoundingTiesAwayFromZeroAndStaysInRange) {
  std::vector<uint8_t> out;
  ComponentReconstruction rec;
  // q = 2: differences of +2 and -2 are exactly half a unit: round away from zero.
  const std::vector<std::uint16_t> x{100, 102, 100, 65535};
  encodeDeltaBlock(x, 2, out, &rec);
  EXPECT_EQ(rec.counts[1], 104);
  EXPECT_EQ(rec.counts[2], 100);
  // Near the top rail rounding up would give 65536: the encoder stays in range instead.
  const std::vector<std::uint16_t> top{65531, 65535};
  out.clear();
  encodeDeltaBlock(top, 3, out, &rec);  // (4 + 4) >> 3 = 1 unit of 8 would reach 65539
  EXPECT_EQ(rec.counts[1], 65531);
}

}  // namespace
}  // namespace staff::telemetry
