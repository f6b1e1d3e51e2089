// Tests of transport/ReplayPacer: the replay schedule as a pure function of packet times (no
// sleeping): speed factor, interleaved kinds, maximum speed, gap shortening, re-anchoring.
#include "journal/ReplayPacer.hpp"

#include <gtest/gtest.h>

#include "config/ReplayOptions.hpp"
#include "core/Error.hpp"

namespace staff::transport {
namespace {

using Clock = ReplayPacer::Clock;
using std::chrono::milliseconds;
constexpr std::int64_t kS = core::kNsPerSecond;

milliseconds after(Clock::time_point due, Clock::time_point start) {
  return std::chrono::duration_cast<milliseconds>(due - start);
}

TEST(ReplayPacer, SpeedFactorScalesStreamTime) {
  const Clock::time_point start{};
  ReplayPacer real(1.0), fast(10.0), slow(0.5);
  const std::int64_t t0 = 1000 * kS;
  for (ReplayPacer* p : {&real, &fast, &slow}) EXPECT_EQ(p->due(t0, start), start);
  EXPECT_EQ(after(real.due(t0 + 3 * kS, start), start), milliseconds(3000));
  EXPECT_EQ(after(fast.due(t0 + 3 * kS, start), start), milliseconds(300));
  EXPECT_EQ(after(slow.due(t0 + 3 * kS, start), start), milliseconds(6000));
  // The anchor is the first call's `now`, not the later ones'.
  EXPECT_EQ(after(real.due(t0 + 4 * kS, start + milliseconds(3500)), start), milliseconds(4000));
}

TEST(ReplayPacer, InterleavedEarlierPacketsGoAtOnceAndDueNeverDecreases) {
  const Clock::time_point start{};
  ReplayPacer p(2.0);
  p.due(0, start);
  const auto science = p.due(4 * kS, start);      // a science packet at 4 s
  const auto pulse = p.due(3 * kS + kS / 2, start);  // a sun pulse inside the previous packet
  EXPECT_EQ(after(science, start), milliseconds(2000));
  EXPECT_EQ(pulse, science);
  EXPECT_EQ(after(p.due(5 * kS, start), start), milliseconds(2500));
}

TEST(ReplayPacer, MaximumSpeedIsAlwaysDue) {
  ReplayPacer p(kMaxSpeed);
  EXPECT_FALSE(p.paced());
  const Clock::time_point now{};
  EXPECT_EQ(p.due(0, now), now);
  EXPECT_EQ(p.due(1000 * kS, now), now);
}

TEST(ReplayPacer, LongSilencesAreShortenedToMaxGap) {
  const Clock::time_point start{};
  ReplayPacer p(1.0, 5.0);
  p.due(0, start);
  EXPECT_EQ(after(p.due(2 * kS, start), start), milliseconds(2000));
  EXPECT_EQ(after(p.due(3602 * kS, start), start), milliseconds(7000));  // an hour -> 5 s
  EXPECT_EQ(after(p.due(3603 * kS, start), start), milliseconds(8000));
}

TEST(ReplayPacer, AJumpBackwardsReanchorsAndResetStartsAgain) {
  const Clock::time_point start{};
  ReplayPacer p(1.0);
  p.due(100 * kS, start);
  p.due(110 * kS, start);
  const auto later = start + milliseconds(20000);
  EXPECT_EQ(p.due(50 * kS, later), later);  // 60 s back: a new anchor
  EXPECT_EQ(after(p.due(51 * kS, later), later), milliseconds(1000));
  p.reset();
  EXPECT_EQ(p.due(51 * kS, start), start);
}

TEST(ReplayOptions, ParsingSpeedsAndTimeBounds) {
  EXPECT_EQ(parseReplaySpeed("max"), kMaxSpeed);
  EXPECT_EQ(parseReplaySpeed("2.5"), 2.5);
  EXPECT_THROW(parseReplaySpeed("0"), core::ConfigError);
  EXPECT_THROW(parseReplaySpeed("-1"), core::ConfigError);
  EXPECT_THROW(parseReplaySpeed("fast"), core::ConfigError);
  EXPECT_EQ(parseTimeBound("810000000000000000", "--start"), 810000000000000000LL);
  EXPECT_EQ(parseTimeBound("-5", "--start"), -5);
  // 2000-01-01T12:00:00 UTC is 12:01:04.184 TT (TT - UTC = 32 s + 32.184 s), after the epoch.
  EXPECT_EQ(parseTimeBound("2000-01-01T12:00:00Z", "--start"), 64'184'000'000LL);
  EXPECT_THROW(parseTimeBound("yesterday", "--stop"), core::ConfigError);
  ReplayOptions o;
  o.start = 10;
  o.stop = 5;
  EXPECT_THROW(o.validate(), core::ConfigError);
}

}  // namespace
}  // namespace staff::transport
