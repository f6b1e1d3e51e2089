// Tests of pipeline/SpacecraftPipeline: every sample out exactly once, in order, across gaps and
// rate switches; SR2, GSE and the spin-plane DC field recovered from a stream with a known field
// (issue 4 end to end through the real pipeline: a 6 Hz wave known in GSE within 0.5% / 0.5 deg).
#include "pipeline/SpacecraftPipeline.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <map>
#include <numbers>

#include "frames/AttitudeHistory.hpp"
#include "pipeline/AnalyticStream.hpp"
#include "pipeline/PipelineTestSupport.hpp"
#include "telemetry/PacketDecoder.hpp"
#include "telemetry/PacketEncoder.hpp"

namespace staff::pipeline {
namespace {

using testing::FieldTone;
using testing::makeStream;
using testing::StreamSpec;

constexpr double kDeg = 180.0 / std::numbers::pi;

using testing::calibrationsFor;
using testing::PipelineRun;

using testing::runPipeline;

// Amplitude/phase of the sinusoid at f (time from t0) in values v over samples where ok.
template <class Get>
std::pair<double, double> fitSinusoid(const std::vector<CalibratedSample>& s, core::Tt2000Ns t0,
                                      double f, Get get) {
  Eigen::Matrix2d a = Eigen::Matrix2d::Zero();
  Eigen::Vector2d b = Eigen::Vector2d::Zero();
  for (const auto& x : s) {
    const double v = get(x);
    if (!std::isfinite(v) || (x.flags & (core::kEdge | core::kNoSpinFit))) continue;
    const double w = 2 * std::numbers::pi * f * static_cast<double>(x.time - t0) * 1e-9;
    const Eigen::Vector2d basis(std::cos(w), -std::sin(w));
    a += basis * basis.transpose();
    b += basis * v;
  }
  const Eigen::Vector2d c = a.ldlt().solve(b);
  return {std::hypot(c(0), c(1)), std::atan2(c(1), c(0))};
}

// GSE by runs (SR2 -> GSE exact at the ends of runs of up to 60 s inside a node interval, linear
// between): within 1e-10 rad (5.7e-9 deg) of the exact per-sample rotation, over 20 minutes of
// NBR (every 60 s node boundary crossed), the DC field and the waveform alike; with the node
// spacing 0 (exact at every query) bit for bit.
TEST(SpacecraftPipeline, GseByRunsStaysWithinABoundOfTheExactRotation) {
  for (const double spacingS : {60.0, 0.0}) {
    PipelineConfig pc;
    pc.spacecraft = 2;
    pc.attitude.gseNodeSpacingS = spacingS;
    StreamSpec spec;
    spec.spacecraft = 2;
    spec.segments = {{core::BitRate::kNbr, 1200.0, 0.0}};
    spec.tones = {{Eigen::Vector3cd(std::complex<double>(2.0, 0.0), std::complex<double>(0.0, 1.0),
                                    std::complex<double>(0.5, 0.5)),
                   6.0},
                  {Eigen::Vector3cd(30.0, -12.0, 8.0), 0.0}};
    const PipelineRun run = runPipeline(spec, pc);
    frames::AttitudeHistory exact(pc.attitude);
    exact.add(spec.t0 + std::llround(spec.attitudeAtS * 1e9), spec.raDeg, spec.decDeg);
    double worst = 0.0;
    std::size_t compared = 0;
    for (const CalibratedSample& x : run.out.samples) {
      const auto m = exact.sr2ToGse(x.time);
      ASSERT_EQ(m.has_value(), (x.flags & core::kAttitudeMissing) == 0);
      if (!m || !std::isfinite(x.bGse.x())) continue;
      const Eigen::Vector3d b = m->matrix() * x.bSr2.v;
      if (spacingS == 0.0) {
        ASSERT_EQ(x.bGse.v, b) << x.sampleIndex;
      }
      worst = std::max(worst, (x.bGse.v - b).norm() / x.bSr2.v.norm());
      if (std::isfinite(x.dcSr2.x()))
        worst = std::max(worst, (x.dcGse.v - m->matrix() * x.dcSr2.v).norm() / x.dcSr2.v.norm());
      ++compared;
    }
    EXPECT_GT(compared, 25'000u);
    EXPECT_LT(worst, 1e-10) << spacingS;
  }
}

// PipelineConfig::gseVectors false (staff calibrate in another frame than GSE): bGse and dcGse
// stay NaN, and every other field of every sample is bit for bit that of the default run, the
// kAttitudeMissing flags included (the stream has samples before its first attitude).
TEST(SpacecraftPipeline, WithoutGseVectorsEverythingElseIsUnchanged) {
  PipelineConfig pc;
  pc.spacecraft = 2;
  StreamSpec spec;
  spec.spacecraft = 2;
  spec.segments = {{core::BitRate::kNbr, 200.0, 0.0}};
  spec.attitudeAtS = 60.0;
  spec.tones = {{Eigen::Vector3cd(2.0, 1.0, 0.5), 6.0}, {Eigen::Vector3cd(30.0, -12.0, 8.0), 0.0}};
  const PipelineRun with = runPipeline(spec, pc);
  pc.gseVectors = false;
  const PipelineRun without = runPipeline(spec, pc);
  ASSERT_EQ(with.out.samples.size(), without.out.samples.size());
  std::size_t gse = 0, missing = 0;
  const auto same = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::memcmp(a.data(), b.data(), sizeof(double) * 3) == 0;
  };
  for (std::size_t i = 0; i < with.out.samples.size(); ++i) {
    const CalibratedSample& a = with.out.samples[i];
    const CalibratedSample& b = without.out.samples[i];
    ASSERT_EQ(a.sampleIndex, b.sampleIndex);
    ASSERT_EQ(a.time, b.time);
    ASSERT_EQ(a.flags, b.flags) << a.sampleIndex;
    ASSERT_TRUE(same(a.bSr2.v, b.bSr2.v) && same(a.dcSr2.v, b.dcSr2.v) &&
                same(a.bDss.v, b.bDss.v) && same(a.bScs.v, b.bScs.v))
        << a.sampleIndex;
    ASSERT_TRUE(b.bGse.v.array().isNaN().all() && b.dcGse.v.array().isNaN().all());
    if (std::isfinite(a.bGse.x())) ++gse;
    if (a.flags & core::kAttitudeMissing) ++missing;
  }
  EXPECT_GT(gse, 2000u);      // the default run had GSE vectors to drop
  EXPECT_GT(missing, 1000u);  // and samples before the attitude
}

TEST(SpacecraftPipeline, WaveKnownInGseIsRecoveredInGse) {
  PipelineConfig pc;
  pc.spacecraft = 2;
  StreamSpec spec;
  spec.spacecraft = 2;
  spec.segments = {{core::BitRate::kNbr, 300.0, 0.0}};
  // Attitude and GSE at mid-stream: the wave is given in GSE and rotated to SR2 by the truth route.
  frames::AttitudeHistory truthAttitude;
  truthAttitude.add(spec.t0, spec.raDeg, spec.decDeg);
  const auto toGse = truthAttitude.sr2ToGse(spec.t0 + 150'000'000'000LL);
  ASSERT_TRUE(toGse.has_value());
  const Eigen::Matrix3d gseToSr2 = toGse->matrix().transpose();
  const Eigen::Vector3cd waveGse(std::complex<double>(2.0, 0.0), std::complex<double>(0.0, 1.0),
                                 std::complex<double>(0.5, 0.5));  // 6 Hz, elliptical
  const Eigen::Vector3d dcGse(30.0, -12.0, 8.0);
  spec.tones = {{gseToSr2.cast<std::complex<double>>() * waveGse, 6.0},
                {(gseToSr2 * dcGse).cast<std::complex<double>>(), 0.0}};
  const PipelineRun run = runPipeline(spec, pc);
  const auto& s = run.out.samples;
  ASSERT_FALSE(s.empty());
  for (int c = 0; c < 3; ++c) {
    const auto [amp, ph] =
        fitSinusoid(s, spec.t0, 6.0, [c](const CalibratedSample& x) { return x.bGse.v(c); });
    const double trueAmp = std::abs(waveGse(c)), truePh = std::arg(waveGse(c));
    EXPECT_LT(std::abs(amp / trueAmp - 1.0), 0.005)
        << "GSE component " << c << " amplitude " << amp;
    EXPECT_LT(std::abs(std::remainder(ph - truePh, 2 * std::numbers::pi)) * kDeg, 0.5)
        << "GSE component " << c;
    std::printf("GSE %c 6 Hz: amplitude error %+.4f%%, phase error %+.4f deg\n", "XYZ"[c],
                100 * (amp / trueAmp - 1),
                std::remainder(ph - truePh, 2 * std::numbers::pi) * kDeg);
  }
  // The spin-plane DC field: SR2 (x, y) of the DC field.
  const Eigen::Vector3d dcSr2 = gseToSr2 * dcGse;
  const double bPerp = std::hypot(dcSr2.x(), dcSr2.y());
  double worst = 0, worstPhase = 0;
  for (const auto& x : s) {
    if (x.flags & (core::kEdge | core::kNoSpinFit | core::kNoSpinModel)) continue;
    worst = std::max(worst, std::abs(x.bPerpNt() / bPerp - 1.0));
    worstPhase = std::max(worstPhase,
                          std::abs(std::remainder(x.dcPhaseRad() - std::atan2(dcSr2.y(), dcSr2.x()),
                                                  2 * std::numbers::pi)));
  }
  EXPECT_LT(worst, 0.002);
  EXPECT_LT(worstPhase * kDeg, 0.2);
  std::printf("B_perp %.3f nT: worst error %.2e, phase %.2e deg\n", bPerp, worst,
              worstPhase * kDeg);
}

TEST(SpacecraftPipeline, EverySampleOnceAcrossGapsAndRateSwitches) {
  PipelineConfig pc;
  StreamSpec spec;
  spec.segments = {{core::BitRate::kNbr, 100.0, 0.0},
                   {core::BitRate::kHbr, 40.0, 0.0},
                   {core::BitRate::kNbr, 60.0, 7.0}};
  spec.dropScience = {50};  // a lost packet inside the first NBR segment
  spec.tones = {{Eigen::Vector3cd(std::complex<double>(20, 0), std::complex<double>(-5, 0),
                                  std::complex<double>(0, 0)),
                 0.0},
                {Eigen::Vector3cd(std::complex<double>(1, 0), std::complex<double>(0, 1),
                                  std::complex<double>(0, 0)),
                 2.0}};
  std::size_t expected = 0;
  const PipelineRun run = runPipeline(spec, pc);
  expected = run.expectedSamples;
  const auto& s = run.out.samples;
  ASSERT_EQ(s.size(), expected);
  for (std::size_t i = 0; i < s.size(); ++i) ASSERT_EQ(s[i].sampleIndex, i);
  // Segments: first, sequence jump (lost packet), rate change, rate change after a gap.
  std::vector<const PipelineEvent*> starts, ends, modes;
  for (const auto& e : run.out.events) {
    if (e.kind == EventKind::kSegmentStart) starts.push_back(&e);
    if (e.kind == EventKind::kSegmentEnd) ends.push_back(&e);
    if (e.kind == EventKind::kModeChange) modes.push_back(&e);
  }
  ASSERT_EQ(starts.size(), 4u);
  ASSERT_EQ(ends.size(), 4u);
  EXPECT_EQ(modes.size(), 2u);
  EXPECT_EQ(starts[1]->start->reason, telemetry::SegmentStartReason::kSequenceJump);
  EXPECT_EQ(starts[1]->start->missingSamples, 25);
  EXPECT_EQ(starts[2]->start->reason, telemetry::SegmentStartReason::kRateChange);
  EXPECT_EQ(starts[3]->start->reason, telemetry::SegmentStartReason::kRateChange);
  std::uint64_t total = 0;
  for (const auto* e : ends) total += e->samples;
  EXPECT_EQ(total, expected);
  // The samples next to each segment boundary carry EDGE; rates follow the segments.
  std::size_t edges = 0;
  for (const auto& x : s) edges += (x.flags & core::kEdge) ? 1 : 0;
  EXPECT_GT(edges, 4u * 500u);
  EXPECT_EQ(s.front().rate, core::BitRate::kNbr);
  EXPECT_EQ(s[starts[2]->firstSampleIndex].rate, core::BitRate::kHbr);
  EXPECT_EQ(run.counters.missingSamples, 25u);
}

// Despin and GSE take the spin model and the attitude as they stood when the sample's window
// completed, whatever the deconvolver's latency (issue 17): a deconvolver that defers windows to
// full FFT blocks (replay, staff calibrate) gives the flags, phases and spin axes of one that
// outputs each window at once (live), even with sun pulses missing (the next pulse comes after the
// window completes: extrapolated in both), late sun-pulse packets and a late attitude packet; the
// waveform differs only by the FFT rounding of other block sizes. Before, the deferred output saw
// later pulses and attitudes: other flags and phases.
TEST(SpacecraftPipeline, FrameStatesDoNotDependOnTheDeconvolverLatency) {
  StreamSpec spec;
  spec.segments = {{core::BitRate::kNbr, 120.0, 0.0},
                   {core::BitRate::kHbr, 40.0, 0.0},
                   {core::BitRate::kNbr, 60.0, 3.0}};
  for (int i = 3; i < 55; i += 4) spec.dropPulses.insert(spec.dropPulses.end(), {i, i + 1});
  spec.pulseDelayS = 1.5;
  spec.attitudeAtS = 30.0;
  spec.attitudeDelayS = 25.0;
  spec.tones = {{Eigen::Vector3cd(std::complex<double>(20, 0), std::complex<double>(-5, 0),
                                  std::complex<double>(3, 0)),
                 0.0},
                {Eigen::Vector3cd(std::complex<double>(1, 0), std::complex<double>(0, 1),
                                  std::complex<double>(0, 0)),
                 1.3}};
  const RateCalibrations cals = calibrationsFor(1);
  PipelineConfig low, throughput;
  low.deconvolver.latency = calibration::DeconvolverLatency::kLow;
  throughput.deconvolver.latency = calibration::DeconvolverLatency::kThroughput;
  const PipelineRun a = runPipeline(spec, low, &cals);
  const PipelineRun b = runPipeline(spec, throughput, &cals);
  ASSERT_EQ(a.out.samples.size(), a.expectedSamples);
  ASSERT_EQ(b.out.samples.size(), a.expectedSamples);
  double rms = 0.0;
  for (const auto& x : a.out.samples)
    if (std::isfinite(x.bSr2.x())) rms += x.bSr2.v.squaredNorm();
  rms = std::sqrt(rms / static_cast<double>(a.out.samples.size()));
  std::size_t extrapolated = 0, withGse = 0;
  double worst = 0.0;
  for (std::size_t i = 0; i < a.out.samples.size(); ++i) {
    const CalibratedSample& x = a.out.samples[i];
    const CalibratedSample& y = b.out.samples[i];
    ASSERT_EQ(x.flags, y.flags) << i << ": " << core::qualityFlagNames(x.flags) << " vs "
                                << core::qualityFlagNames(y.flags);
    ASSERT_EQ(std::isnan(x.spinPhaseRad), std::isnan(y.spinPhaseRad)) << i;
    if (!std::isnan(x.spinPhaseRad)) {
      ASSERT_EQ(x.spinPhaseRad, y.spinPhaseRad) << i;
    }
    extrapolated += (x.flags & core::kSpinPhaseExtrapolated) ? 1 : 0;
    if (std::isfinite(x.bGse.x())) {
      ++withGse;
      worst = std::max(worst, (x.bGse.v - y.bGse.v).norm());
    }
    if (std::isfinite(x.bSr2.x())) worst = std::max(worst, (x.bSr2.v - y.bSr2.v).norm());
  }
  // The stream exercises what it is meant to: extrapolated phases, and GSE only once the late
  // attitude has arrived.
  EXPECT_GT(extrapolated, 1000u);
  EXPECT_GT(withGse, 1000u);
  EXPECT_LT(withGse, a.out.samples.size());
  EXPECT_LE(worst, 1e-11 * rms);  // FFT rounding of other block sizes
  std::printf("%zu samples, %zu extrapolated, %zu with GSE, worst difference %.2e of the rms\n",
              a.out.samples.size(), extrapolated, withGse, worst / rms);
}

TEST(SpacecraftPipeline, GseIsNotInventedBeforeTheFirstAttitude) {
  PipelineConfig pc;
  StreamSpec spec;
  spec.segments = {{core::BitRate::kNbr, 60.0, 0.0}};
  spec.attitudeAtS = 30.0;
  spec.tones = {{Eigen::Vector3cd(std::complex<double>(20, 0), std::complex<double>(0, 0),
                                  std::complex<double>(0, 0)),
                 0.0}};
  const PipelineRun run = runPipeline(spec, pc);
  std::size_t missing = 0, present = 0;
  for (const auto& x : run.out.samples) {
    const bool before = x.time < spec.t0 + 30'000'000'000LL;
    EXPECT_EQ((x.flags & core::kAttitudeMissing) != 0, before) << x.sampleIndex;
    if (before) {
      EXPECT_TRUE(std::isnan(x.bGse.x()));
      ++missing;
    } else {
      ++present;
    }
  }
  EXPECT_EQ(missing, 750u);
  EXPECT_EQ(present, 750u);
}

TEST(SpacecraftPipeline, SamplesBeforeTheFirstSunPulseHaveNoSr2) {
  PipelineConfig pc;
  StreamSpec spec;
  spec.segments = {{core::BitRate::kNbr, 60.0, 0.0}};
  spec.firstPulseS = 10.1;
  spec.tones = {{Eigen::Vector3cd(std::complex<double>(20, 0), std::complex<double>(0, 0),
                                  std::complex<double>(0, 0)),
                 0.0}};
  const PipelineRun run = runPipeline(spec, pc);
  // The spin model extrapolates backwards from the first pulse once it is known (flagged), and the
  // fit could not use a phase for samples that came before the pulse: NO_SPIN_FIT there.
  std::size_t noFit = 0;
  for (const auto& x : run.out.samples) {
    if (x.flags & core::kNoSpinFit) ++noFit;
    if (x.time < spec.t0 + 10'100'000'000LL) {
      EXPECT_TRUE(x.flags & core::kSpinPhaseExtrapolated);
    }
  }
  EXPECT_GT(noFit, 0u);
  bool sawStart = false;
  for (const auto& e : run.out.events) sawStart |= e.kind == EventKind::kSpinModelStart;
  EXPECT_TRUE(sawStart);
}

TEST(SpacecraftPipeline, AConfirmedClockStepForgetsThePulsesOfTheOldClock) {
  // ICD 8 v1.2: HBR with a sun pulse every 4 s; from packet 40 on the on-board clock reads 20.3 s
  // earlier (counts follow on), the pulses with it. The front end confirms the step; the pulses of
  // the old clock at those clock times (still in the model) must not despin the new samples: each
  // is despun from the new pulses, or not at all. (Without forgetPulses the samples output in the
  // 4.5 s before the new pulses are confirmed were interpolated between the old ones, 27 deg off.)
  const core::Tt2000Ns t0 = 536500869184000000;
  const core::Tt2000Ns back = 20'300'000'000;  // 20.3 s: inside the old pulses, another phase
  constexpr int kPackets = 80, kStep = 40;
  std::vector<std::vector<std::uint8_t>> packets;
  std::vector<std::uint16_t> v(450, 32768);
  int pulseSeq = 0;
  core::Tt2000Ns firstNewPulse = 0;
  telemetry::PacketDecoder dec(telemetry::ApidMap::defaults());
  for (int i = 0; i < kPackets; ++i) {
    const core::Tt2000Ns shift = i >= kStep ? back : 0;
    for (double tp = 0.37 + 4.0 * pulseSeq; tp < i + 1.0; tp = 0.37 + 4.0 * ++pulseSeq) {
      const core::Tt2000Ns tpNs = t0 + std::llround(tp * 1e9) - (tp >= kStep ? back : 0);
      packets.push_back(telemetry::encodeSunPulsePacket(0x102, static_cast<std::uint16_t>(pulseSeq),
                                                        tpNs, 1, 4'000'000));
      if (tp >= kStep && firstNewPulse == 0) {
        EXPECT_TRUE(dec.decode(packets.back()).ok);
        firstNewPulse = dec.sunPulse().time;
      }
    }
    telemetry::ScienceHeader h;
    h.apid = 0x101;
    h.sequenceCount = static_cast<std::uint16_t>(i);
    h.t0 = t0 + i * 1'000'000'000LL - shift;
    h.spacecraft = 1;
    h.rate = core::BitRate::kHbr;
    packets.push_back(telemetry::encodeSciencePacket(h, {v, v, v}));
  }
  telemetry::TelemetryFrontEnd fe(telemetry::ApidMap::defaults());
  PipelineConfig pc;
  SpacecraftPipeline p(pc, calibrationsFor(1));
  PipelineOutput out;
  std::vector<telemetry::FrontEndItem> items;
  for (const auto& b : packets) {
    items.clear();
    fe.push(b, items);
    for (const auto& it : items) p.push(it, out);
  }
  items.clear();
  fe.flush(items);
  for (const auto& it : items) p.push(it, out);
  p.flush(out);
  EXPECT_EQ(fe.counters().timeSteps[0], 1u);
  EXPECT_EQ(fe.counters().timeSteps[1], 1u);
  ASSERT_EQ(out.samples.size(), static_cast<std::size_t>(kPackets) * 450u);
  int modelStarts = 0;
  for (const auto& e : out.events) modelStarts += e.kind == EventKind::kSpinModelStart;
  EXPECT_EQ(modelStarts, 2);
  std::size_t despun = 0, wrong = 0;
  for (const auto& x : out.samples) {
    if (x.segment != 2 || (x.flags & core::kNoSpinModel)) continue;
    ++despun;
    const double turns = static_cast<double>(x.time - firstNewPulse) * 1e-9 / 4.0;
    const double expected = 2 * std::numbers::pi * (turns - std::floor(turns));
    if (std::abs(std::remainder(x.spinPhaseRad - expected, 2 * std::numbers::pi)) > 1e-6) ++wrong;
  }
  EXPECT_GT(despun, 15000u);
  EXPECT_EQ(wrong, 0u) << "of " << despun << " samples of the new clock despun";
}

// A replay seek back (staffd's control socket): the front end and the pipeline start afresh at
// an earlier place. The old segment ends (SEGMENT_END, every sample out), the new one is segment
// 2 with reason seek, the sample index goes on (every index once, in order), the spin model starts
// again from the new place's pulses, and away from the segment edges the samples sought back are
// the ones the first pass gave for the same times (the same input, the same calibration).
TEST(SpacecraftPipeline, ASeekBackStartsAFreshSegmentWithTheIndexGoingOn) {
  StreamSpec spec;
  spec.segments = {{core::BitRate::kNbr, 120.0, 0.0}};
  spec.tones = {{Eigen::Vector3cd(std::complex<double>(20, 0), std::complex<double>(-5, 0),
                                  std::complex<double>(0, 0)),
                 0.0},
                {Eigen::Vector3cd(std::complex<double>(1, 0), std::complex<double>(0, 1),
                                  std::complex<double>(0, 0)),
                 2.0}};
  const auto stream = makeStream(spec, frames::FrameChain{frames::FrameChainConfig{}});
  auto timeOf = [](const std::vector<std::uint8_t>& b) {
    return core::cucToTt2000(
        core::CucTime{telemetry::readBe32(b.data() + 6), telemetry::readBe16(b.data() + 10)});
  };
  const core::Tt2000Ns back = spec.t0 + 30 * core::kNsPerSecond;
  std::size_t cut = 0, from = 0;  // feed [0, cut), seek, feed [from, end)
  while (cut < stream.packets.size() &&
         timeOf(stream.packets[cut]) < spec.t0 + 110 * core::kNsPerSecond)
    ++cut;
  while (timeOf(stream.packets[from]) < back) ++from;
  telemetry::TelemetryFrontEnd fe(telemetry::ApidMap::defaults());
  SpacecraftPipeline p(PipelineConfig{}, calibrationsFor(1));
  PipelineOutput out;
  std::vector<telemetry::FrontEndItem> items;
  auto feed = [&](std::size_t a, std::size_t b) {
    for (std::size_t i = a; i < b; ++i) {
      items.clear();
      fe.push(stream.packets[i], items);
      for (const auto& it : items) p.push(it, out);
    }
  };
  feed(0, cut);
  items.clear();
  fe.seek(items);
  for (const auto& it : items) p.push(it, out);
  p.seek(out);
  const std::size_t beforeSeek = out.samples.size();
  ASSERT_EQ(beforeSeek, p.samplesIn());  // the old segment is all out
  feed(from, stream.packets.size());
  items.clear();
  fe.flush(items);
  for (const auto& it : items) p.push(it, out);
  p.flush(out);
  const auto& s = out.samples;
  for (std::size_t i = 0; i < s.size(); ++i) ASSERT_EQ(s[i].sampleIndex, i);
  EXPECT_EQ(beforeSeek, 110u * 25u);  // [0 s, 110 s)
  EXPECT_EQ(s.size(), 200u * 25u);    // and [30 s, 120 s) again
  std::vector<const PipelineEvent*> starts;
  int ends = 0, modelStarts = 0;
  for (const auto& e : out.events) {
    if (e.kind == EventKind::kSegmentStart) starts.push_back(&e);
    ends += e.kind == EventKind::kSegmentEnd;
    modelStarts += e.kind == EventKind::kSpinModelStart;
  }
  ASSERT_EQ(starts.size(), 2u);
  EXPECT_EQ(starts[1]->segment, 2u);
  EXPECT_EQ(starts[1]->reason, "seek");
  EXPECT_EQ(starts[1]->firstSampleIndex, beforeSeek);
  EXPECT_EQ(ends, 2);
  EXPECT_EQ(modelStarts, 2);
  EXPECT_EQ(s[beforeSeek].time, back);
  // The same times in both passes, away from the edges and with a spin model in both: the same
  // SR2 field (to rounding: the deconvolver's state is the same kernel over the same samples).
  std::map<core::Tt2000Ns, const CalibratedSample*> first;
  for (std::size_t i = 0; i < beforeSeek; ++i) first[s[i].time] = &s[i];
  std::size_t compared = 0;
  constexpr std::uint32_t kSkip = core::kEdge | core::kNoSpinModel | core::kNoSpinFit;
  for (std::size_t i = beforeSeek; i < s.size(); ++i) {
    const auto it = first.find(s[i].time);
    if (it == first.end() || (s[i].flags & kSkip) || (it->second->flags & kSkip)) continue;
    ++compared;
    for (int c = 0; c < 3; ++c)
      ASSERT_NEAR(s[i].bSr2.v[c], it->second->bSr2.v[c],
                  1e-9 * (1.0 + std::abs(it->second->bSr2.v[c])))
          << "t " << s[i].time;
  }
  // [30 s, 110 s) in both, less Nkern/2 (20 s) of EDGE at the seek's start and the first pass's
  // end, less the first seconds without a spin model or fit after the seek.
  EXPECT_GT(compared, 800u);
}

}  // namespace
}  // namespace staff::pipeline
