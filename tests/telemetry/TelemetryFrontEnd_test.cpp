// Tests of telemetry/TelemetryFrontEnd: every offered packet is accepted or counted under one
// reason.
#include "telemetry/TelemetryFrontEnd.hpp"

#include <gtest/gtest.h>

#include "telemetry/Golden.hpp"
#include "telemetry/PacketEncoder.hpp"

namespace staff::telemetry {
namespace {

TEST(TelemetryFrontEnd, CountsEveryPacket) {
  TelemetryFrontEnd fe(ApidMap::defaults());
  std::vector<FrontEndItem> out;
  fe.push(golden::kGoldenDelta12, out);
  fe.push(golden::kGoldenDelta12, out);  // duplicate
  fe.push(golden::kGoldenSunPulse, out);
  fe.push(golden::kGoldenAttitude, out);
  auto bad = golden::kGoldenRaw;
  bad[20] ^= 1;
  fe.push(bad, out);                                 // crc
  fe.push(std::vector<std::uint8_t>{1, 2, 3}, out);  // length
  fe.flush(out);
  const auto& c = fe.counters();
  EXPECT_EQ(c.packets, 6u);
  EXPECT_EQ(c.accepted[0], 1u);
  EXPECT_EQ(c.accepted[1], 1u);
  EXPECT_EQ(c.accepted[2], 1u);
  EXPECT_EQ(c.rejected[static_cast<std::size_t>(RejectReason::kDuplicate)], 1u);
  EXPECT_EQ(c.rejected[static_cast<std::size_t>(RejectReason::kCrc)], 1u);
  EXPECT_EQ(c.rejected[static_cast<std::size_t>(RejectReason::kLength)], 1u);
  EXPECT_EQ(c.rejectedTotal() + c.accepted[0] + c.accepted[1] + c.accepted[2], c.packets);
  EXPECT_EQ(c.samples, 4u);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_TRUE(std::holds_alternative<TrackedScience>(out[0]));
  EXPECT_TRUE(std::holds_alternative<SunPulsePacket>(out[1]));
  EXPECT_TRUE(std::holds_alternative<AttitudePacket>(out[2]));
}

// FGM vector packets (ICD 10) are accepted on their own APID, counted by kind, their vectors and
// invalid vectors counted; the corrupt ones rejected by reason; science is not affected.
TEST(TelemetryFrontEnd, FgmPacketsAreTrackedAndCounted) {
  TelemetryFrontEnd fe(ApidMap::defaults());
  std::vector<FrontEndItem> out;
  fe.push(golden::kGoldenDelta12, out);
  fe.push(golden::kGoldenFgm, out);
  fe.push(golden::kGoldenFgm, out);  // duplicate
  fe.push(golden::kGoldenFgmPeriod0, out);
  fe.push(golden::kGoldenFgmShort, out);
  // The next FGM packet: count + 1, three periods later (CUC-rounded on the wire).
  const std::vector<std::array<float, 3>> b(4, {1.0f, -1.0f, 0.5f});
  fe.push(encodeFgmPacket(0x304, 43, 4'309'000'000 + 3 * 44'643'000, 3, 44643, b), out);
  fe.flush(out);
  const auto& c = fe.counters();
  EXPECT_EQ(c.packets, 6u);
  EXPECT_EQ(c.accepted[0], 1u);
  EXPECT_EQ(c.accepted[3], 2u);
  EXPECT_EQ(c.rejected[static_cast<std::size_t>(RejectReason::kDuplicate)], 1u);
  EXPECT_EQ(c.rejected[static_cast<std::size_t>(RejectReason::kField)], 1u);
  EXPECT_EQ(c.rejected[static_cast<std::size_t>(RejectReason::kBlockLength)], 1u);
  EXPECT_EQ(c.rejectedTotal() + c.accepted[0] + c.accepted[3], c.packets);
  EXPECT_EQ(c.fgmVectors, 7u);
  EXPECT_EQ(c.fgmInvalidVectors, 1u);
  EXPECT_EQ(c.timeSteps[3], 0u);
  EXPECT_EQ(c.samples, 4u);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_TRUE(std::holds_alternative<TrackedScience>(out[0]));
  ASSERT_TRUE(std::holds_alternative<FgmPacket>(out[1]));
  EXPECT_EQ(std::get<FgmPacket>(out[1]).n, 3);
  EXPECT_EQ(std::get<FgmPacket>(out[2]).header.sequenceCount, 43);
}

TEST(TelemetryFrontEnd, StreamsPerApidAreIndependent) {
  TelemetryFrontEnd fe(ApidMap::defaults());
  std::vector<FrontEndItem> out;
  std::vector<std::uint16_t> v(10, 1000);
  for (int sc = 1; sc <= 2; ++sc) {
    for (int i = 0; i < 3; ++i) {
      ScienceHeader h;
      h.apid = static_cast<std::uint16_t>(0x100 * sc + 1);
      h.spacecraft = static_cast<std::uint8_t>(sc);
      h.sequenceCount = static_cast<std::uint16_t>(i);
      h.t0 = i * 400'000'000LL;
      fe.push(encodeSciencePacket(h, {v, v, v}), out);
    }
  }
  EXPECT_EQ(fe.counters().segments, 2u);
  EXPECT_EQ(fe.counters().gaps, 0u);
  EXPECT_EQ(out.size(), 6u);
}

}  // namespace
}  // namespace staff::telemetry
