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
  const auto science = p.due(4 * kS, start);         // a science packet at 4 s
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

// Replay control: a speed change continues from the stream time the schedule had reached, so the
// packets after it keep their spacing at the new speed (no burst, no stall).
TEST(ReplayPacer, ASpeedChangeContinuesFromThePositionReached) {
  const Clock::time_point start{};
  ReplayPacer p(1.0);
  p.due(0, start);
  EXPECT_EQ(after(p.due(10 * kS, start), start), milliseconds(10000));
  // At 4 s of wall time, stream time 4 s is reached; from there 10x: 10 s is due 0.6 s later.
  const auto at = start + milliseconds(4000);
  EXPECT_EQ(p.position(at), 4 * kS);
  p.setSpeed(10.0, at);
  EXPECT_EQ(p.speed(), 10.0);
  EXPECT_EQ(after(p.due(10 * kS, at), start), milliseconds(4600));
  EXPECT_EQ(after(p.due(20 * kS, at), start), milliseconds(5600));
  // Maximum speed: everything at once; back to 1x from the latest time seen.
  p.setSpeed(ReplayPacer::kMaxSpeedFactor, at);
  EXPECT_FALSE(p.paced());
  EXPECT_EQ(p.due(30 * kS, at), at);
  p.setSpeed(1.0, at);
  EXPECT_EQ(after(p.due(31 * kS, at), start),
            milliseconds(4000));  // re-anchored at the next packet
  EXPECT_EQ(after(p.due(33 * kS, at), start), milliseconds(6000));
}

// A pause holds the position: the schedule re-anchored there at the resume goes on with the same
// spacing, the pause's wait not turned into a burst of overdue packets.
TEST(ReplayPacer, ReanchorAfterAPauseKeepsTheSpacing) {
  const Clock::time_point start{};
  ReplayPacer p(2.0);
  p.due(0, start);
  p.due(10 * kS, start);                             // pending, due at 5 s
  const auto pausedAt = start + milliseconds(1000);  // stream time 2 s reached
  const core::Tt2000Ns held = p.position(pausedAt);
  EXPECT_EQ(held, 2 * kS);
  const auto resumedAt = start + milliseconds(61000);  // a minute later
  p.reanchor(held, resumedAt);
  EXPECT_EQ(after(p.due(10 * kS, resumedAt), start), milliseconds(65000));  // 8 s of stream at 2x
  // The position never runs past the latest time seen (a packet is not due before it is read).
  EXPECT_EQ(p.position(resumedAt + milliseconds(100000)), 10 * kS);
}

}  // namespace
}  // namespace staff::transport
