// Tests of frames/SpinPhaseModel: phase from sun pulses (ICD 5, ICD 9) against a known spin.
#include "frames/SpinPhaseModel.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "core/Error.hpp"

namespace staff::frames {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr core::Tt2000Ns kNs = 1;
constexpr core::Tt2000Ns kSecond = core::kNsPerSecond;

// The bound on the model's phase error away from flagged pulses.
constexpr double kPhaseAccuracyRad = 0.01 * kDeg;

double angleDiff(double a, double b) {
  return std::remainder(a - b, kTwoPi);
}

// A known spin: period T0 until tA, then a linear ramp to T1 at tB, then T1 (times in seconds
// from `base`). turns(t) = integral of dt / T(t) is closed-form, and so are the pulse times.
struct TrueSpin {
  double t0 = 4.0, t1 = 4.0;    // periods before and after the ramp, s
  double tA = 1e30, tB = 1e30;  // ramp start and end, s (default: no ramp)

  double rate() const { return (t1 - t0) / (tB - tA); }  // dT/dt in the ramp
  double period(double t) const {
    if (t <= tA) return t0;
    if (t >= tB) return t1;
    return t0 + rate() * (t - tA);
  }
  double turns(double t) const {
    if (t <= tA) return t / t0;
    const double kA = tA / t0;
    if (t <= tB) return kA + std::log(period(t) / t0) / rate();
    return kA + std::log(t1 / t0) / rate() + (t - tB) / t1;
  }
  // Time of the start of spin k (turns == k).
  double pulseTime(double k) const {
    const double kA = tA / t0;
    if (k <= kA) return k * t0;
    const double kB = kA + std::log(t1 / t0) / rate();
    if (k <= kB) return tA + t0 * (std::exp(rate() * (k - kA)) - 1.0) / rate();
    return tB + (k - kB) * t1;
  }
};

struct Pulse {
  core::Tt2000Ns t;
  double periodS;
  bool bad = false;  // deliberately wrong: must be flagged
};

const core::Tt2000Ns kBase = *core::parseUtcIso("2005-03-01T00:00:00Z");

core::Tt2000Ns at(double seconds) {
  return kBase + std::llround(seconds * 1e9);
}

// Pulses of `spin` for spins 0..count-1, with uniform timing jitter of +-jitterNs (fixed seed),
// reported periods rounded to the microsecond as in ICD 5, and the listed spins left out.
std::vector<Pulse> makePulses(const TrueSpin& spin, int count, core::Tt2000Ns jitterNs,
                              const std::set<int>& missing, unsigned seed = 42) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<core::Tt2000Ns> jitter(-jitterNs, jitterNs);
  std::vector<Pulse> out;
  for (int k = 0; k < count; ++k) {
    const double t = spin.pulseTime(k);
    const core::Tt2000Ns j = jitter(rng);
    if (missing.count(k)) continue;
    out.push_back({at(t) + j, std::round(spin.period(t) * 1e6) / 1e6});
  }
  return out;
}

SpinPhaseModel feed(const std::vector<Pulse>& pulses, const SpinPhaseModelConfig& c = {},
                    double phi0 = 0.0) {
  SpinPhaseModel m(c, phi0);
  for (const Pulse& p : pulses) m.addPulse(p.t, p.periodS);
  return m;
}

// Samples of a 25 Hz clock whose first sample is not on a nanosecond grid point of the pulses.
const core::SampleClock kClock(kBase + 123'456'789, 25);

double trueSecondsOf(std::int64_t k) {
  return kClock.secondsFrom(kBase, k);
}

TEST(SpinPhaseModel, NoPulseMeansNoModel) {
  const SpinPhaseModel m({}, 0.0);
  const SpinPhase p = m.evaluate(kBase);
  EXPECT_EQ(p.flags, core::kNoSpinModel);
  EXPECT_TRUE(std::isnan(p.phiRad));
  EXPECT_TRUE(std::isnan(p.periodS));
}

TEST(SpinPhaseModel, PhaseIsPhi0AtEveryPulseAndLinearBetween) {
  const double phi0 = 5.9;  // near 2 pi: the output still wraps into [0, 2 pi)
  SpinPhaseModel m({}, phi0);
  m.addPulse(at(0.0), 4.0);
  m.addPulse(at(4.0), 4.0);
  m.addPulse(at(8.2), 4.2);
  EXPECT_NEAR(m.evaluate(at(4.0)).phiRad, phi0, 1e-15);
  EXPECT_NEAR(m.evaluate(at(1.0)).phiRad, std::fmod(phi0 + kTwoPi / 4, kTwoPi), 1e-12);
  EXPECT_NEAR(m.evaluate(at(4.0 + 2.1)).phiRad, std::fmod(phi0 + kTwoPi / 2, kTwoPi), 1e-12);
  EXPECT_DOUBLE_EQ(m.evaluate(at(5.0)).periodS, 4.2);
  EXPECT_EQ(m.evaluate(at(5.0)).flags, 0u);
  for (double t = 0.0; t < 8.2; t += 0.01) {
    const double phi = m.evaluate(at(t)).phiRad;
    ASSERT_GE(phi, 0.0);
    ASSERT_LT(phi, kTwoPi);
  }
}

TEST(SpinPhaseModel, MissingPulsesAreBridgedByWholeSpins) {
  // A uniform 4 s spin without jitter, every pulse but 0, 1, 5 and 6 missing: phase exactly
  // 2 pi round(gap/T) over each interval, so it is phi0 at the missing pulse times too.
  SpinPhaseModel m({}, 0.0);
  for (int k : {0, 1, 5, 6}) EXPECT_EQ(m.addPulse(at(4.0 * k), 4.0), PulseVerdict::kAccepted);
  for (int k : {2, 3, 4}) EXPECT_NEAR(std::sin(m.evaluate(at(4.0 * k)).phiRad), 0.0, 1e-15);
  EXPECT_NEAR(m.evaluate(at(9.0)).phiRad, kTwoPi / 4, 1e-15);
  EXPECT_DOUBLE_EQ(m.evaluate(at(9.0)).periodS, 4.0);
  EXPECT_EQ(m.counts().accepted, 4u);
}

// The full scenario of the issue: jitter, missing pulses, a period change and bad pulses.
struct Scenario {
  TrueSpin spin;
  std::vector<Pulse> stream;  // what the model is fed, bad pulses included
  std::vector<Pulse> clean;   // the same without the bad pulses
  core::Tt2000Ns jitterNs = 20'000;
  int maxBridgedTurnsInRamp = 2;
};

Scenario makeScenario() {
  Scenario s;
  // 4.00 s -> 4.02 s over 1000 s: dT/dt = 2e-5, a brisk change for a spinning spacecraft.
  s.spin.t0 = 4.0;
  s.spin.t1 = 4.02;
  s.spin.tA = 1000.0;
  s.spin.tB = 2000.0;
  // Spin 13 and 40-44 missing (constant period), 380 missing (in the ramp); 200 and 600 replaced
  // by bad ones.
  const std::set<int> missing = {13, 40, 41, 42, 43, 44, 200, 380, 600};
  s.clean = makePulses(s.spin, 750, s.jitterNs, missing);
  // Spin 650 on time but with a corrupt period field (4.5 s instead of 4.02 s): its time fits
  // the spin range [4.02, 4.5] s, so it is a good pulse and is used; its period is not.
  for (Pulse& p : s.clean) {
    if (std::abs(p.t - at(s.spin.pulseTime(650))) < 100'000) p.periodS = 4.5;
  }
  s.stream = s.clean;
  auto insertAt = [&](const Pulse& p) {
    s.stream.insert(std::upper_bound(s.stream.begin(), s.stream.end(), p,
                                     [](const Pulse& a, const Pulse& b) { return a.t < b.t; }),
                    p);
  };
  // A spurious pulse 0.37 spin after spin 100.
  insertAt({at(s.spin.pulseTime(100) + 0.37 * 4.0), 4.0, true});
  // Spin 200 time-tagged 5 ms late, spin 600 2 ms early (tolerance 0.1 deg
  // = 1.1 ms).
  insertAt({at(s.spin.pulseTime(200)) + 5'000'000, 4.0, true});
  insertAt({at(s.spin.pulseTime(600)) - 2'000'000, 4.02, true});
  return s;
}

TEST(SpinPhaseModel, BadPulsesAreFlaggedAndEveryGoodOneAccepted) {
  const Scenario s = makeScenario();
  SpinPhaseModel m({}, 0.0);
  int bad = 0;
  for (const Pulse& p : s.stream) {
    const PulseVerdict v = m.addPulse(p.t, p.periodS);
    EXPECT_EQ(v, p.bad ? PulseVerdict::kFlagged : PulseVerdict::kAccepted)
        << "pulse at " << static_cast<double>(p.t - kBase) * 1e-9 << " s, residual "
        << m.lastResidualS();
    bad += p.bad ? 1 : 0;
  }
  EXPECT_EQ(bad, 3);
  EXPECT_EQ(m.counts().flagged, 3u);
  EXPECT_EQ(m.counts().accepted, s.clean.size());
  EXPECT_EQ(m.counts().newSegments, 0u);
}

TEST(SpinPhaseModel, FlaggedPulsesAreNotUsed) {
  // The model fed the bad pulses gives the same phase, bit for bit, as the model that never saw
  // them; only kSpinPhaseSuspect differs, and only within one spin of a flagged pulse.
  const Scenario s = makeScenario();
  const SpinPhaseModel withBad = feed(s.stream), withoutBad = feed(s.clean);
  std::vector<core::Tt2000Ns> badTimes;
  for (const Pulse& p : s.stream)
    if (p.bad) badTimes.push_back(p.t);
  const std::int64_t last = kClock.nearestIndex(s.clean.back().t);
  int suspect = 0;
  for (std::int64_t k = 0; k < last; ++k) {
    const SpinPhase a = withBad.evaluate(kClock, k), b = withoutBad.evaluate(kClock, k);
    ASSERT_EQ(a.phiRad, b.phiRad) << k;
    ASSERT_EQ(a.periodS, b.periodS) << k;
    ASSERT_EQ(a.flags & ~core::kSpinPhaseSuspect, b.flags) << k;
    // The window is one spin period (suspectWindowTurns = 1) of the model, 4.00 to 4.02 s here.
    const core::Tt2000Ns t = kClock.timeNs(k);
    auto within = [&](double seconds) {
      return std::any_of(badTimes.begin(), badTimes.end(), [&](core::Tt2000Ns tb) {
        return std::abs(t - tb) < std::llround(seconds * 1e9);
      });
    };
    const bool suspectFlag = (a.flags & core::kSpinPhaseSuspect) != 0;
    ASSERT_TRUE(suspectFlag || !within(3.99)) << k;
    ASSERT_TRUE(!suspectFlag || within(4.03)) << k;
    if (a.flags & core::kSpinPhaseSuspect) ++suspect;
  }
  // Three windows of two spins at 25 Hz.
  EXPECT_NEAR(suspect, 3 * 2 * 4.0 * 25, 3 * 2 * 0.03 * 25);
}

TEST(SpinPhaseModel, PhaseErrorBelowHundredthOfADegreeAwayFromFlaggedPulses) {
  const Scenario s = makeScenario();
  const SpinPhaseModel m = feed(s.stream);
  // Error budget of linear interpolation between pulses (docs/frames.md): timing jitter J moves
  // the phase by at most 2 pi J / T; a period ramp adds (pi/4) |dT/dt| n^2 over an interval of n
  // spins.
  const double jitterBound = kTwoPi * static_cast<double>(s.jitterNs) * 1e-9 / s.spin.t0;
  const double rampBound = std::numbers::pi / 4 * std::abs(s.spin.rate()) *
                           s.maxBridgedTurnsInRamp * s.maxBridgedTurnsInRamp;
  const double bound = jitterBound + rampBound;
  ASSERT_LT(bound, kPhaseAccuracyRad);
  const std::int64_t first = kClock.nearestIndex(s.clean.front().t) + 1;
  const std::int64_t last = kClock.nearestIndex(s.clean.back().t) - 1;
  double worst = 0.0, worstRamp = 0.0, worstGap = 0.0;
  std::int64_t used = 0;
  for (std::int64_t k = first; k <= last; ++k) {
    const SpinPhase p = m.evaluate(kClock, k);
    ASSERT_FALSE(p.flags & (core::kSpinPhaseExtrapolated | core::kNoSpinModel)) << k;
    if (p.flags & core::kSpinPhaseSuspect) continue;
    const double t = trueSecondsOf(k);
    const double err = std::abs(angleDiff(p.phiRad, kTwoPi * s.spin.turns(t)));
    worst = std::max(worst, err);
    if (t > s.spin.tA && t < s.spin.tB) worstRamp = std::max(worstRamp, err);
    if (t > s.spin.pulseTime(39) && t < s.spin.pulseTime(45)) worstGap = std::max(worstGap, err);
    ++used;
  }
  std::printf(
      "  phase error: worst %.5f deg (ramp %.5f, 6-spin gap %.5f), bound %.5f deg, "
      "%lld samples\n",
      worst / kDeg, worstRamp / kDeg, worstGap / kDeg, bound / kDeg, static_cast<long long>(used));
  EXPECT_LT(worst, bound);
  EXPECT_LT(worst, kPhaseAccuracyRad);
  EXPECT_GT(used, 70000);
}

TEST(SpinPhaseModel, GenuinePeriodChangeIsTrackedThroughTheReportedPeriod) {
  // A step from 4.0 s to 4.4 s (a manoeuvre) between two pulses: the reported periods follow,
  // so every pulse fits round(gap/T) with them and is accepted; the measured period follows too.
  SpinPhaseModel m({}, 0.0);
  double t = 0.0;
  for (int k = 0; k < 10; ++k, t += 4.0) EXPECT_EQ(m.addPulse(at(t), 4.0), PulseVerdict::kAccepted);
  const double stepAt = t;
  for (int k = 0; k < 10; ++k, t += 4.4) {
    const double reported = k == 0 ? 4.0 : 4.4;  // the first pulse after the step ends a 4.0 s spin
    EXPECT_EQ(m.addPulse(at(t), reported), PulseVerdict::kAccepted) << k;
  }
  EXPECT_EQ(m.counts().flagged, 0u);
  EXPECT_DOUBLE_EQ(m.evaluate(at(stepAt + 4.4 * 5 + 1.1)).periodS, 4.4);
  EXPECT_NEAR(m.evaluate(at(stepAt + 4.4 * 5 + 1.1)).phiRad, kTwoPi / 4, 1e-12);
}

TEST(SpinPhaseModel, AnOnBoardTimeJumpReanchorsAfterThreeAgreeingPulses) {
  // Pulse times jump by 1.3 s while the reported period stays 4 s: the pulses after the jump all
  // disagree with the model, but agree with each other; the third starts a new segment.
  SpinPhaseModel m({}, 0.0);
  for (int k = 0; k < 10; ++k) m.addPulse(at(4.0 * k), 4.0);
  const double jump = 1.3;
  EXPECT_EQ(m.addPulse(at(40.0 + jump), 4.0), PulseVerdict::kFlagged);
  EXPECT_EQ(m.addPulse(at(44.0 + jump), 4.0), PulseVerdict::kFlagged);
  EXPECT_EQ(m.addPulse(at(48.0 + jump), 4.0), PulseVerdict::kNewSegment);
  EXPECT_EQ(m.addPulse(at(52.0 + jump), 4.0), PulseVerdict::kAccepted);
  EXPECT_EQ(m.counts().flagged, 2u);
  EXPECT_EQ(m.counts().newSegments, 1u);
  // The new segment is interpolated: phase 0 at its pulses.
  const SpinPhase inNew = m.evaluate(at(45.0 + jump));
  EXPECT_NEAR(inNew.phiRad, kTwoPi / 4, 1e-12);
  EXPECT_TRUE(inNew.flags & core::kSpinPhaseSuspect);  // within a spin of a flagged pulse
  EXPECT_FALSE(inNew.flags & core::kSpinPhaseExtrapolated);
  EXPECT_EQ(m.evaluate(at(50.0 + jump)).flags, 0u);
  // Between the old segment and the new one: extrapolated from the nearer end.
  const SpinPhase between = m.evaluate(at(36.0 + 4.0 * 0.25));
  EXPECT_TRUE(between.flags & core::kSpinPhaseExtrapolated);
  EXPECT_NEAR(between.phiRad, kTwoPi / 4, 1e-12);
}

TEST(SpinPhaseModel, APulseFarAheadDoesNotFreezeTheModel) {
  // ICD 8 v1.2: a corrupt or forged pulse at CUC coarse 0xFFFFFFFF (2094) opens a segment (the gap
  // is too long to bridge). The genuine pulses after it are behind it: the third of them agreeing
  // with each other replaces it, and the model follows the genuine spin again.
  SpinPhaseModel m({}, 0.0);
  for (int k = 0; k < 10; ++k) m.addPulse(at(4.0 * k), 4.0);
  EXPECT_EQ(m.addPulse(core::cucToTt2000({0xFFFFFFFF, 0}), 4.0), PulseVerdict::kNewSegment);
  EXPECT_EQ(m.addPulse(at(40.0), 4.0), PulseVerdict::kOutOfOrder);
  EXPECT_EQ(m.addPulse(at(44.0), 4.0), PulseVerdict::kOutOfOrder);
  EXPECT_EQ(m.addPulse(at(48.0), 4.0), PulseVerdict::kNewSegment);
  for (int k = 13; k < 20; ++k)
    EXPECT_EQ(m.addPulse(at(4.0 * k), 4.0), PulseVerdict::kAccepted) << k;
  EXPECT_EQ(m.storedPulses(), 10u + 10u);  // the far pulse is gone
  const SpinPhase p = m.evaluate(at(61.0));
  EXPECT_EQ(p.flags, 0u);
  EXPECT_NEAR(p.phiRad, kTwoPi / 4, 1e-12);
  // A stray pulse behind the model that nothing agrees with stays dropped.
  EXPECT_EQ(m.addPulse(at(70.5), 4.0), PulseVerdict::kOutOfOrder);
  EXPECT_EQ(m.addPulse(at(80.0), 4.0), PulseVerdict::kAccepted);
  EXPECT_EQ(m.counts().outOfOrder, 3u);
}

TEST(SpinPhaseModel, AFlaggedPulseAheadDoesNotBlockTheNextOnes) {
  // A pulse 100.3 s ahead, within the bridge: flagged (it does not fit whole spins), and the
  // pulses that follow, before it in time, are accepted as usual.
  SpinPhaseModel m({}, 0.0);
  for (int k = 0; k < 10; ++k) m.addPulse(at(4.0 * k), 4.0);
  EXPECT_EQ(m.addPulse(at(136.3), 4.0), PulseVerdict::kFlagged);
  for (int k = 10; k < 20; ++k)
    EXPECT_EQ(m.addPulse(at(4.0 * k), 4.0), PulseVerdict::kAccepted) << k;
  EXPECT_EQ(m.counts().outOfOrder, 0u);
  EXPECT_TRUE(m.evaluate(at(136.0)).flags & core::kSpinPhaseSuspect);  // its window stays
  EXPECT_FALSE(m.evaluate(at(70.0)).flags & core::kSpinPhaseSuspect);
}

TEST(SpinPhaseModel, AClockSetBackReanchorsOnTheNewPulses) {
  // The on-board clock goes back 3 h: pulses come 3 h earlier than the last accepted one, with a
  // phase of their own. The third replaces every pulse from the first of them on.
  SpinPhaseModel m({}, 0.0);
  const double back = -3 * 3600.0 + 1.7;
  for (int k = 0; k < 3000; ++k) m.addPulse(at(4.0 * k), 4.0);
  EXPECT_EQ(m.addPulse(at(12000.0 + back), 4.0), PulseVerdict::kOutOfOrder);
  EXPECT_EQ(m.addPulse(at(12004.0 + back), 4.0), PulseVerdict::kOutOfOrder);
  EXPECT_EQ(m.addPulse(at(12008.0 + back), 4.0), PulseVerdict::kNewSegment);
  EXPECT_EQ(m.addPulse(at(12012.0 + back), 4.0), PulseVerdict::kAccepted);
  const SpinPhase p = m.evaluate(at(12005.0 + back));
  EXPECT_EQ(p.flags, 0u);
  EXPECT_NEAR(p.phiRad, kTwoPi / 4, 1e-9);
}

TEST(SpinPhaseModel, IsolatedBadPulsesDoNotReanchor) {
  // Flagged pulses that do not agree with each other (two spurious ones with good pulses
  // between) never start a segment.
  SpinPhaseModel m({}, 0.0);
  for (int k = 0; k < 30; ++k) {
    m.addPulse(at(4.0 * k), 4.0);
    if (k % 3 == 1) {
      EXPECT_EQ(m.addPulse(at(4.0 * k + 1.1 + 0.1 * k), 4.0), PulseVerdict::kFlagged);
    }
  }
  EXPECT_EQ(m.counts().newSegments, 0u);
  EXPECT_EQ(m.counts().accepted, 30u);
}

TEST(SpinPhaseModel, ExtrapolationUsesTheLastMeasuredPeriodAndIsFlagged) {
  const SpinPhaseModelConfig c;
  SpinPhaseModel m(c, 0.25);
  m.addPulse(at(0.0), 4.0);
  m.addPulse(at(4.0), 4.0);
  m.addPulse(at(8.0005), 4.0);  // measured 4.0005 s (within the 1.1 ms tolerance), reported 4 s
  const core::Tt2000Ns last = at(8.0005);
  // After the last pulse: phi0 + 2 pi (t - t_last) / 4.0005.
  const SpinPhase after = m.evaluate(last + kSecond);
  EXPECT_EQ(after.flags, core::kSpinPhaseExtrapolated);
  EXPECT_DOUBLE_EQ(after.periodS, 4.0005);
  EXPECT_NEAR(after.phiRad, 0.25 + kTwoPi * 1.0 / 4.0005, 1e-12);
  // Before the first pulse: backwards with the first interval's period.
  const SpinPhase before = m.evaluate(at(-1.0));
  EXPECT_EQ(before.flags, core::kSpinPhaseExtrapolated);
  EXPECT_NEAR(before.phiRad, 0.25 - kTwoPi / 4.0 + kTwoPi, 1e-12);
  // Up to maxExtrapolationS, then no model.
  const core::Tt2000Ns limit = std::llround(c.maxExtrapolationS * 1e9);
  EXPECT_EQ(m.evaluate(last + limit).flags, core::kSpinPhaseExtrapolated);
  EXPECT_EQ(m.evaluate(last + limit + kNs).flags, core::kNoSpinModel);
  EXPECT_EQ(m.evaluate(at(0.0) - limit).flags, core::kSpinPhaseExtrapolated);
  EXPECT_EQ(m.evaluate(at(0.0) - limit - kNs).flags, core::kNoSpinModel);
}

TEST(SpinPhaseModel, ASinglePulseExtrapolatesWithItsReportedPeriod) {
  SpinPhaseModel m({}, 0.0);
  m.addPulse(at(0.0), 4.0);
  const SpinPhase p = m.evaluate(at(1.0));
  EXPECT_EQ(p.flags, core::kSpinPhaseExtrapolated);
  EXPECT_NEAR(p.phiRad, kTwoPi / 4, 1e-12);
  EXPECT_DOUBLE_EQ(p.periodS, 4.0);
}

TEST(SpinPhaseModel, ALongGapStartsANewSegment) {
  SpinPhaseModelConfig c;
  c.maxBridgeS = 100.0;
  c.maxExtrapolationS = 20.0;
  SpinPhaseModel m(c, 0.0);
  m.addPulse(at(0.0), 4.0);
  m.addPulse(at(4.0), 4.0);
  EXPECT_EQ(m.addPulse(at(4.0 + 4.0 * 26), 4.0), PulseVerdict::kNewSegment);  // 104 s gap
  EXPECT_EQ(m.addPulse(at(4.0 + 4.0 * 27), 4.0), PulseVerdict::kAccepted);
  EXPECT_EQ(m.evaluate(at(10.0)).flags, core::kSpinPhaseExtrapolated);   // near the old end
  EXPECT_EQ(m.evaluate(at(50.0)).flags, core::kNoSpinModel);             // 46 s from both ends
  EXPECT_EQ(m.evaluate(at(100.0)).flags, core::kSpinPhaseExtrapolated);  // near the new start
  EXPECT_NEAR(m.evaluate(at(99.0)).phiRad, kTwoPi * 3 / 4, 1e-12);
  EXPECT_EQ(m.evaluate(at(110.0)).flags, 0u);
}

// Bit-equal doubles, NaN equal to NaN (the phase of kNoSpinModel samples).
bool sameBits(double a, double b) {
  return (std::isnan(a) && std::isnan(b)) || a == b;
}

TEST(SpinPhaseModel, BlockEvaluationGivesTheBitsOfPerSampleEvaluation) {
  // Bridged gaps, a ramp, flagged pulses with their suspect windows, a segment break after a long
  // gap with extrapolation and no-model stretches, samples before the first pulse: the phases of
  // runs of samples (of random lengths, as packets and deconvolver blocks cut them) are those of
  // evaluate(clock, k), bit for bit, flags included.
  Scenario s = makeScenario();
  SpinPhaseModelConfig c;
  c.maxBridgeS = 100.0;
  c.maxExtrapolationS = 20.0;
  SpinPhaseModel m(c, 0.3);
  for (const Pulse& p : s.stream) m.addPulse(p.t + 5 * kSecond, p.periodS);
  const core::Tt2000Ns end = s.stream.back().t + 5 * kSecond;
  for (int k = 0; k < 40; ++k) m.addPulse(end + (300 + 4 * k) * kSecond, 4.0);  // 300 s later
  const core::SampleClock clock(kBase + 123'456'789, 25);
  const std::int64_t last = clock.nearestIndex(end + 500 * kSecond);
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<std::int64_t> length(1, 3000);
  std::vector<SpinPhase> block;
  std::int64_t suspect = 0, extrapolated = 0, none = 0;
  for (std::int64_t k0 = 0; k0 < last;) {
    block.assign(static_cast<std::size_t>(length(rng)), SpinPhase{});
    m.evaluate(clock, k0, block);
    for (std::size_t j = 0; j < block.size(); ++j) {
      const SpinPhase one = m.evaluate(clock, k0 + static_cast<std::int64_t>(j));
      ASSERT_TRUE(sameBits(block[j].phiRad, one.phiRad)) << k0 + static_cast<std::int64_t>(j);
      ASSERT_TRUE(sameBits(block[j].periodS, one.periodS)) << k0 + static_cast<std::int64_t>(j);
      ASSERT_EQ(block[j].flags, one.flags) << k0 + static_cast<std::int64_t>(j);
      suspect += (one.flags & core::kSpinPhaseSuspect) != 0;
      extrapolated += (one.flags & core::kSpinPhaseExtrapolated) != 0;
      none += (one.flags & core::kNoSpinModel) != 0;
    }
    k0 += static_cast<std::int64_t>(block.size());
  }
  // Every kind of sample was met.
  EXPECT_GT(suspect, 100);
  EXPECT_GT(extrapolated, 100);
  EXPECT_GT(none, 100);
}

TEST(SpinPhaseModel, BlockExtrapolationAfterTheLastPulseGivesThePerSampleBits) {
  // The newest samples of a stream lie after the last pulse (evaluate(clock, k0, out) takes them
  // as one run): with and without a flagged pulse whose suspect window reaches past the last
  // accepted one, up to and beyond maxExtrapolationS, every run start and length.
  for (const bool flagged : {false, true}) {
    SpinPhaseModelConfig c;
    c.maxExtrapolationS = 6.0;
    SpinPhaseModel m(c, 0.3);
    const core::Tt2000Ns t0 = 1'000 * kSecond;
    for (int k = 0; k < 5; ++k) m.addPulse(t0 + k * 4'000'123'457LL, 4.000123457);
    if (flagged) {  // 1.3 s after the last accepted pulse, disagreeing with the model
      ASSERT_EQ(m.addPulse(t0 + 4 * 4'000'123'457LL + 1'300'000'000LL, 4.0),
                PulseVerdict::kFlagged);
    }
    const core::SampleClock clock(t0 + 3 * 4'000'000'000LL + 7'777, 450);
    std::int64_t suspect = 0, none = 0;
    for (int length : {1, 7, 450, 4096}) {
      std::vector<SpinPhase> block;
      for (std::int64_t k0 = 0; k0 < 6'000; k0 += length) {
        block.assign(static_cast<std::size_t>(length), SpinPhase{});
        m.evaluate(clock, k0, block);
        for (std::size_t j = 0; j < block.size(); ++j) {
          const SpinPhase one = m.evaluate(clock, k0 + static_cast<std::int64_t>(j));
          ASSERT_TRUE(sameBits(block[j].phiRad, one.phiRad)) << k0 + static_cast<std::int64_t>(j);
          ASSERT_TRUE(sameBits(block[j].periodS, one.periodS));
          ASSERT_EQ(block[j].flags, one.flags) << k0 + static_cast<std::int64_t>(j);
          suspect += (one.flags & core::kSpinPhaseSuspect) != 0;
          none += (one.flags & core::kNoSpinModel) != 0;
        }
      }
    }
    EXPECT_GT(none, 100);  // past maxExtrapolationS
    if (flagged) {
      EXPECT_GT(suspect, 100);
    } else {
      EXPECT_EQ(suspect, 0);
    }
  }
}

TEST(SpinPhaseModel, ToleranceIsAPhaseAngle) {
  // 0.1 deg of phase: 1.11 ms at a 4 s spin, 5.6 ms at a 20 s spin.
  for (double period : {4.0, 20.0}) {
    const double tolS = 0.1 / 360.0 * period;
    SpinPhaseModel m({}, 0.0);
    m.addPulse(at(0.0), period);
    EXPECT_EQ(m.addPulse(at(period + 0.9 * tolS), period), PulseVerdict::kAccepted) << period;
    EXPECT_EQ(m.addPulse(at(2 * period + 2.2 * tolS), period), PulseVerdict::kFlagged) << period;
    EXPECT_NEAR(m.lastResidualS(), 1.3 * tolS, 1e-9);
  }
}

TEST(SpinPhaseModel, BadInputIsCountedNotUsed) {
  SpinPhaseModel m({}, 0.0);
  EXPECT_EQ(m.addPulse(at(0.0), 0.0), PulseVerdict::kInvalid);
  EXPECT_EQ(m.addPulse(at(0.0), std::nan("")), PulseVerdict::kInvalid);
  EXPECT_EQ(m.addPulse(at(0.0), 4294.967295), PulseVerdict::kInvalid);  // 0xFFFFFFFF us
  EXPECT_EQ(m.addPulse(at(0.0), 4.0), PulseVerdict::kAccepted);
  EXPECT_EQ(m.addPulse(at(0.0), 4.0), PulseVerdict::kOutOfOrder);  // duplicate
  EXPECT_EQ(m.addPulse(at(4.0), 4.0), PulseVerdict::kAccepted);
  EXPECT_EQ(m.addPulse(at(2.0), 4.0), PulseVerdict::kOutOfOrder);
  EXPECT_EQ(m.counts().invalid, 3u);
  EXPECT_EQ(m.counts().outOfOrder, 2u);
  EXPECT_EQ(m.counts().accepted, 2u);
  EXPECT_EQ(m.storedPulses(), 2u);
}

TEST(SpinPhaseModel, ExactSampleClockVariantKeepsLongRunsExact) {
  // 450 Hz samples fall between nanoseconds (2222222.2 ns apart). With pulses exactly 4 s apart,
  // the true phase is a ratio of integers; evaluate(clock, k) matches it to rounding, while the
  // time rounded to the nanosecond is off by up to 2 pi * 0.5 ns / 4 s = 7.9e-10 rad.
  SpinPhaseModel m({}, 0.0);
  const core::Tt2000Ns t0 = kBase + 1;
  const core::SampleClock clock(t0, 450);
  const std::int64_t tenDays = 450LL * 86400 * 10;
  const core::Tt2000Ns firstPulse = clock.timeNs(tenDays) - 3 * 4 * kSecond;
  for (int k = 0; k < 6; ++k) m.addPulse(firstPulse + k * 4 * kSecond, 4.0);
  double worstExact = 0.0, worstRounded = 0.0;
  for (std::int64_t k = tenDays; k < tenDays + 900; ++k) {
    // Exact phase: ((t0 - tp) * 450 + k * 1e9) / (450 * 4e9) turns, as integers.
    __extension__ typedef __int128 i128;
    const i128 num =
        static_cast<i128>(t0 - firstPulse) * 450 + static_cast<i128>(k) * 1'000'000'000;
    const i128 den = static_cast<i128>(450) * 4'000'000'000;
    const double frac = static_cast<double>(((num % den) + den) % den) / static_cast<double>(den);
    const double truth = kTwoPi * frac;
    worstExact = std::max(worstExact, std::abs(angleDiff(m.evaluate(clock, k).phiRad, truth)));
    worstRounded =
        std::max(worstRounded, std::abs(angleDiff(m.evaluate(clock.timeNs(k)).phiRad, truth)));
  }
  EXPECT_LT(worstExact, 8 * std::numeric_limits<double>::epsilon() * kTwoPi);
  EXPECT_LE(worstRounded, kTwoPi * 0.5e-9 / 4.0 * 1.001);
  EXPECT_GT(worstRounded, 100 * worstExact);  // the difference the exact variant makes
}

TEST(SpinPhaseModel, MemoryIsConstantOverMonths) {
  // 60 days of 4 s pulses (1.3 million), a bad one every 50: history stays at its bounds, the
  // recent phase stays exact, and times older than the history have no model.
  SpinPhaseModelConfig c;
  SpinPhaseModel m(c, 0.0);
  const int n = 60 * 86400 / 4;
  for (int k = 0; k < n; ++k) {
    m.addPulse(kBase + k * 4 * kSecond, 4.0);
    if (k % 50 == 7) m.addPulse(kBase + k * 4 * kSecond + 1'500'000'000, 4.0);
    if (k % 100000 == 0) {
      EXPECT_LE(m.storedPulses(), c.maxPulses);
      EXPECT_LE(m.storedFlaggedWindows(), c.maxFlaggedPulses);
    }
  }
  EXPECT_EQ(m.storedPulses(), c.maxPulses);
  EXPECT_EQ(m.storedFlaggedWindows(), c.maxFlaggedPulses);
  EXPECT_EQ(m.counts().accepted, static_cast<std::uint64_t>(n));
  EXPECT_EQ(m.counts().flagged, static_cast<std::uint64_t>(n / 50));
  const core::Tt2000Ns recent = kBase + (n - 3) * 4 * kSecond + kSecond;
  EXPECT_NEAR(m.evaluate(recent).phiRad, kTwoPi / 4, 1e-12);
  EXPECT_EQ(m.evaluate(kBase + 4 * kSecond).flags, core::kNoSpinModel);
}

TEST(SpinPhaseModel, CopyAndResetMidStreamGiveIdenticalOutput) {
  const Scenario s = makeScenario();
  SpinPhaseModel a({}, 0.0);
  const std::size_t half = s.stream.size() / 2;
  for (std::size_t i = 0; i < half; ++i) a.addPulse(s.stream[i].t, s.stream[i].periodS);
  SpinPhaseModel b = a;  // copy mid-stream
  SpinPhaseModel c({}, 0.0);
  for (std::size_t i = 0; i < 20; ++i) c.addPulse(s.stream[i].t + 7, 4.1);  // some history...
  c.reset();                                                                // ...forgotten
  for (std::size_t i = 0; i < half; ++i) c.addPulse(s.stream[i].t, s.stream[i].periodS);
  for (std::size_t i = half; i < s.stream.size(); ++i) {
    // Evaluating in between must not change anything either.
    (void)b.evaluate(s.stream[i].t - 1000);
    a.addPulse(s.stream[i].t, s.stream[i].periodS);
    b.addPulse(s.stream[i].t, s.stream[i].periodS);
    c.addPulse(s.stream[i].t, s.stream[i].periodS);
  }
  for (std::int64_t k = 0; k < kClock.nearestIndex(s.stream.back().t) + 100; k += 7) {
    const SpinPhase pa = a.evaluate(kClock, k), pb = b.evaluate(kClock, k),
                    pc = c.evaluate(kClock, k);
    ASSERT_EQ(pa.phiRad, pb.phiRad);
    ASSERT_EQ(pa.phiRad, pc.phiRad);
    ASSERT_EQ(pa.flags, pb.flags);
    ASSERT_EQ(pa.flags, pc.flags);
  }
}

// The field a validation error names, or "" when the configuration is accepted.
std::string rejectedField(const SpinPhaseModelConfig& c) {
  try {
    c.validate();
  } catch (const core::ConfigError& e) {
    EXPECT_FALSE(e.fix().empty());
    return e.field();
  }
  return "";
}

TEST(SpinPhaseModel, ConfigValidationNamesTheField) {
  EXPECT_EQ(rejectedField({}), "");
  const std::string p = "frames.spin_phase.";
  {
    SpinPhaseModelConfig c;
    c.pulseToleranceRad = 0.0;
    EXPECT_EQ(rejectedField(c), p + "pulse_tolerance_rad");
    c.pulseToleranceRad = 2.0;  // more than a quarter spin
    EXPECT_EQ(rejectedField(c), p + "pulse_tolerance_rad");
  }
  {
    SpinPhaseModelConfig c;
    c.minPeriodS = 70.0;
    EXPECT_EQ(rejectedField(c), p + "min_period_s");
  }
  {
    SpinPhaseModelConfig c;
    c.periodUncertaintyS = -1e-6;
    EXPECT_EQ(rejectedField(c), p + "period_uncertainty_s");
  }
  {
    SpinPhaseModelConfig c;
    c.maxBridgeS = 10.0;
    EXPECT_EQ(rejectedField(c), p + "max_bridge_s");
  }
  {
    SpinPhaseModelConfig c;
    c.maxExtrapolationS = std::nan("");
    EXPECT_EQ(rejectedField(c), p + "max_extrapolation_s");
  }
  {
    SpinPhaseModelConfig c;
    c.suspectWindowTurns = -1;
    EXPECT_EQ(rejectedField(c), p + "suspect_window_turns");
  }
  {
    SpinPhaseModelConfig c;
    c.reanchorAfterPulses = 1;
    EXPECT_EQ(rejectedField(c), p + "reanchor_after_pulses");
  }
  {
    SpinPhaseModelConfig c;
    c.maxPulses = 1;
    EXPECT_EQ(rejectedField(c), p + "max_pulses");
  }
  {
    SpinPhaseModelConfig c;
    c.maxFlaggedPulses = 0;
    EXPECT_EQ(rejectedField(c), p + "max_flagged_pulses");
  }
  EXPECT_THROW(SpinPhaseModel({}, std::nan("")), core::ConfigError);
}

}  // namespace
}  // namespace staff::frames
