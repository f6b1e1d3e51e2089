// Tests of simulation/StreamSimulator: the forward model is the inverse of the frame chain
// (transfer function off: identity to 1e-9), packet accounting (kinds, losses, sequence counts
// modulo 16384, emission order, what the ground decodes), constant memory and incremental output,
// seeds.
#include "simulation/StreamSimulator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>

#include "core/Error.hpp"
#include "frames/AttitudeHistory.hpp"
#include "frames/SpinPhaseModel.hpp"
#include "telemetry/PacketDecoder.hpp"
#include "telemetry/TelemetryFrontEnd.hpp"

namespace staff::simulation {
namespace {

struct SimRun {
  std::vector<SimPacket> packets;
  std::vector<TruthSample> truth;
  SimCounters counters;
  std::size_t maxRetained = 0;
  std::size_t maxBatchTruth = 0;
  int calls = 0;
};

SimRun runAll(const ScenarioSpec& spec, const StreamGeometry& geometry = {}, bool keep = true) {
  StreamSimulator sim(spec, geometry);
  SimRun r;
  SimBatch batch;
  while (sim.next(batch)) {
    ++r.calls;
    r.maxRetained = std::max(r.maxRetained, sim.retainedItems());
    r.maxBatchTruth = std::max(r.maxBatchTruth, batch.truth.size());
    if (keep) {
      for (auto& p : batch.packets) r.packets.push_back(std::move(p));
      for (auto& t : batch.truth) r.truth.push_back(t);
    }
    batch.clear();
  }
  EXPECT_TRUE(sim.done());
  r.counters = sim.counters();
  return r;
}

ScenarioSpec busyScenario() {
  ScenarioSpec s;
  s.spacecraft = 3;
  s.durationS = 150.0;
  s.start = *core::parseUtcIso("2004-08-12T11:00:00Z");
  s.seed = 42;
  s.spin.periodS = 4.2;
  s.spin.periodDriftSPerS = 1e-5;
  s.spin.jitterRmsS = 1e-4;
  s.spin.dropoutProbability = 0.1;
  s.attitude = {95.0, -61.0, {{70.0, 97.0, -60.0}}, 30.0};
  s.dcField.levelGseNt = {40.0, -25.0, 15.0};
  s.dcField.rotationRateDegPerS = 0.2;
  s.dcField.reversal = ReversalSpec{100.0, 2.0, 0.8};
  WaveSpec w;
  w.frequencyHz = 2.2;
  w.amplitudeNt = 3.0;
  w.polarisation = Polarisation::kRight;
  w.thetaKbDeg = 30.0;
  s.waves.push_back(w);
  s.turbulence.levelAt1HzNt2PerHz = 1e-2;
  s.turbulence.tonesPerDecade = 10;
  return s;
}

// A frame chain that is not the paper's: non-orthogonal sensors, BBS_to_SRS with a tilt (so the
// general path, not Sect. 5.9's Rz), phi0 != 0.
frames::FrameChainConfig tiltedChain() {
  frames::FrameChainConfig c;
  c.scsToOss << 1.0, 0.003, -0.002, 0.001, 1.0, 0.004, -0.003, 0.002, 1.0;
  c.bbsToSrs =
      Eigen::AngleAxisd(0.01, Eigen::Vector3d(1.0, 2.0, 0.5).normalized()).toRotationMatrix() *
      frames::defaultBbsToSrs();
  c.phi0Rad = 0.7;
  return c;
}

// With alpha = 1 V/nT the analogue output is B_SCS itself: the ground's frame chain, spin model
// (fed every pulse, dropped ones too) and attitude history take it back to the truth in SR2 and
// GSE.
TEST(StreamSimulator, TransferFunctionOffIsTheIdentityThroughTheChain) {
  ScenarioSpec s = busyScenario();
  s.instrument.transfer = TransferMode::kOff;
  s.sensorNoise.scale = 0.0;
  StreamGeometry g;
  g.chain = tiltedChain();
  const SimRun r = runAll(s, g);
  const frames::FrameChain chain(g.chain);
  ASSERT_FALSE(chain.isSimplified());
  frames::SpinPhaseModelConfig spinConfig;
  spinConfig.pulseToleranceRad = 0.01;  // 1e-4 s jitter at 4.2 s: 1.5e-4 rad per pulse
  frames::SpinPhaseModel spin(spinConfig, chain.phi0Rad());
  frames::AttitudeHistory attitude;
  telemetry::PacketDecoder decoder(telemetry::ApidMap::defaults());
  for (const SimPacket& p : r.packets) {
    ASSERT_TRUE(decoder.decode(p.bytes).ok);
    if (p.kind == telemetry::PacketKind::kSunPulse) {
      ASSERT_EQ(spin.addPulse(decoder.sunPulse().time, decoder.sunPulse().spinPeriodUs * 1e-6),
                frames::PulseVerdict::kAccepted);
    }
    if (p.kind == telemetry::PacketKind::kAttitude)
      attitude.add(decoder.attitude().time, decoder.attitude().raDeg, decoder.attitude().decDeg);
  }
  ASSERT_EQ(r.truth.size(), r.counters.samples);
  double worstSr2 = 0.0, worstGse = 0.0, worstPhase = 0.0;
  std::size_t compared = 0;
  for (const TruthSample& t : r.truth) {
    const frames::SpinPhase ph = spin.evaluate(t.time);
    // After the scenario's last pulse the rotation follows the interval to the next (never sent)
    // pulse, while the ground extrapolates with the last one (and flags it): not comparable.
    if (ph.flags & core::kSpinPhaseExtrapolated) continue;
    ++compared;
    worstPhase = std::max(
        worstPhase, std::abs(std::remainder(ph.phiRad - t.spinPhaseRad, 2 * std::numbers::pi)));
    const core::Vec3<core::frame::Scs> scs(t.voltsScs[0], t.voltsScs[1], t.voltsScs[2]);
    const auto sr2 = chain.scsToSr2(ph.phiRad) * scs;
    const auto gse = *attitude.sr2ToGse(t.time) * sr2;
    const double scale = std::max(1.0, t.bGse.norm());
    worstSr2 = std::max(worstSr2, (sr2.v - t.bSr2.v).norm() / scale);
    worstGse = std::max(worstGse, (gse.v - t.bGse.v).norm() / scale);
  }
  EXPECT_GT(compared, r.truth.size() * 9 / 10);
  std::printf("TF off: worst SR2 %.2e, GSE %.2e (relative to |B|), spin phase %.2e rad\n", worstSr2,
              worstGse, worstPhase);
  EXPECT_LT(worstPhase, 1e-11);
  EXPECT_LT(worstSr2, 1e-9);
  EXPECT_LT(worstGse, 1e-9);
}

TEST(StreamSimulator, PacketAccountingKindsLossesSequenceCountsAndOrder) {
  ScenarioSpec s = busyScenario();
  s.durationS = 700.0;
  s.rate = core::BitRate::kNbr;
  s.rateChanges = {{200.0, core::BitRate::kHbr}, {210.0, core::BitRate::kNbr}};
  s.telemetry.samplesPerPacket = 1;  // > 16384 science packets: the sequence count wraps
  s.telemetry.packetLossProbability = 0.05;
  s.turbulence.levelAt1HzNt2PerHz = 0.0;
  s.waves.clear();
  const SimRun r = runAll(s);
  const SimCounters& c = r.counters;
  // Samples: 200 s and 490 s at 25/s, 10 s at 450/s.
  EXPECT_EQ(c.samples, 200u * 25 + 10u * 450 + 490u * 25);
  EXPECT_EQ(c.sciencePackets, c.samples);
  EXPECT_EQ(c.segments, 3u);
  EXPECT_GT(c.sciencePacketsLost, 0u);
  EXPECT_GT(c.sunPulsesDropped, 0u);
  EXPECT_EQ(c.samplesLost, c.sciencePacketsLost);
  // Attitude packets: every 30 s from 0 (24 in 700 s) and the change at 70 s.
  EXPECT_EQ(c.attitudePackets, 25u);
  std::map<telemetry::PacketKind, std::uint64_t> made, lost;
  std::map<std::uint16_t, int> lastSeq;
  core::Tt2000Ns lastEmit = 0;
  telemetry::PacketDecoder decoder(telemetry::ApidMap::defaults());
  for (const SimPacket& p : r.packets) {
    ++made[p.kind];
    if (p.lost) ++lost[p.kind];
    EXPECT_GE(p.emitTime, lastEmit) << "emission order";
    lastEmit = p.emitTime;
    const auto h = telemetry::parsePrimaryHeader(p.bytes.data());
    // A dropped sun pulse takes no count; a packet lost in transit does (ICD 2).
    if (p.kind == telemetry::PacketKind::kSunPulse && p.lost) continue;
    if (lastSeq.count(h.apid)) {
      EXPECT_EQ(h.sequenceCount, (lastSeq[h.apid] + 1) % 16384) << "APID " << h.apid;
    }
    lastSeq[h.apid] = h.sequenceCount;
    ASSERT_TRUE(decoder.decode(p.bytes).ok);
    if (p.kind == telemetry::PacketKind::kScience) {
      // One-sample packets: emitted at their only sample, whose time the header carries to the
      // CUC tick (2^-16 s: within 7.7 us).
      const auto& sp = decoder.science();
      EXPECT_LE(std::abs(p.emitTime - sp.t0), 7630);
      EXPECT_EQ(sp.n, 1);
    }
  }
  EXPECT_EQ(made[telemetry::PacketKind::kScience], c.sciencePackets);
  EXPECT_EQ(lost[telemetry::PacketKind::kScience], c.sciencePacketsLost);
  EXPECT_EQ(made[telemetry::PacketKind::kSunPulse], c.sunPulses);
  EXPECT_EQ(lost[telemetry::PacketKind::kSunPulse], c.sunPulsesDropped);
  EXPECT_EQ(made[telemetry::PacketKind::kAttitude], c.attitudePackets);
  EXPECT_EQ(lost[telemetry::PacketKind::kAttitude], c.attitudePacketsLost);
  EXPECT_GT(c.sciencePackets, 16384u);
  // Sun pulses: one per turn of the drifting spin within the scenario.
  // tau_k - tau_0 = T(tau_0) (e^{dk} - 1) / d, so the pulses before the end number ceil(K) with
  // K = ln(1 + d (D - tau_0) / T(tau_0)) / d (jitter of 1e-4 s does not move one across the end).
  const double d = s.spin.periodDriftSPerS, tau0 = s.spin.firstPulseS;
  const double turns = std::log1p(d * (s.durationS - tau0) / (s.spin.periodS + d * tau0)) / d;
  EXPECT_EQ(c.sunPulses, static_cast<std::uint64_t>(std::ceil(turns)));

  // What the ground makes of the delivered packets.
  telemetry::TelemetryFrontEnd fe(telemetry::ApidMap::defaults());
  std::vector<telemetry::FrontEndItem> items;
  std::uint64_t delivered = 0, decodedSamples = 0;
  for (const SimPacket& p : r.packets) {
    if (p.lost) continue;
    ++delivered;
    items.clear();
    fe.push(p.bytes, items);
    for (const auto& it : items)
      if (const auto* t = std::get_if<telemetry::TrackedScience>(&it))
        decodedSamples += t->packet.n;
  }
  items.clear();
  fe.flush(items);
  for (const auto& it : items)
    if (const auto* t = std::get_if<telemetry::TrackedScience>(&it)) decodedSamples += t->packet.n;
  EXPECT_EQ(fe.counters().packets, delivered);
  EXPECT_EQ(fe.counters().rejectedTotal(), 0u);
  EXPECT_EQ(decodedSamples, c.samples - c.samplesLost);
  std::uint64_t sent = 0;
  for (const TruthSample& t : r.truth) sent += t.sent ? 1 : 0;
  EXPECT_EQ(sent, decodedSamples);
}

TEST(StreamSimulator, ScienceTimesFollowTheSampleClockAcrossRateSwitches) {
  ScenarioSpec s = busyScenario();
  s.durationS = 40.0;
  s.attitude.changes.clear();
  s.dcField.reversal.reset();
  s.rateChanges = {{10.0, core::BitRate::kHbr}, {20.5, core::BitRate::kNbr}};
  s.telemetry.samplesPerPacket = 0;
  const SimRun r = runAll(s);
  telemetry::PacketDecoder decoder(telemetry::ApidMap::defaults());
  std::size_t k = 0;
  for (const SimPacket& p : r.packets) {
    if (p.kind != telemetry::PacketKind::kScience) continue;
    ASSERT_TRUE(decoder.decode(p.bytes).ok);
    const auto& sp = decoder.science();
    ASSERT_LT(k + sp.n - 1, r.truth.size());
    // Whole-second packets from CUC-tick segment starts: the header carries the time exactly.
    EXPECT_EQ(sp.t0, r.truth[k].time);
    EXPECT_EQ(p.emitTime, r.truth[k + sp.n - 1].time);
    EXPECT_EQ(sp.rate, r.truth[k].rate);
    for (int i = 0; i < sp.n; ++i)
      for (int c = 0; c < 3; ++c)
        ASSERT_EQ(sp.counts[c][i], r.truth[k + i].counts[c]) << "decode(encode(x)) == x";
    k += sp.n;
  }
  EXPECT_EQ(k, r.truth.size());
  EXPECT_EQ(r.counters.segments, 3u);
  // 10 s NBR, 10.5 s HBR, 19.5 s NBR.
  EXPECT_EQ(r.truth.size(), 250u + 4725u + 488u);
}

TEST(StreamSimulator, MemoryIsConstantAndOutputIncremental) {
  ScenarioSpec s;
  s.start = *core::parseUtcIso("2003-03-01T00:00:00Z");
  s.durationS = 3600.0;
  s.dcField.levelGseNt = {10.0, 5.0, -3.0};
  s.attitude.decDeg = -60.0;
  s.spin.dropoutProbability = 0.05;
  s.sensorNoise.scale = 0.0;
  StreamSimulator sim(s);
  SimBatch batch;
  ASSERT_TRUE(sim.next(batch));
  // The first block already gives packets and truth, before most of the scenario is computed.
  EXPECT_GT(batch.packets.size(), 10u);
  EXPECT_GT(batch.truth.size(), 1000u);
  EXPECT_LT(sim.fraction(), 0.05);
  batch.clear();
  std::size_t maxRetained = 0, maxTruth = 0, maxPackets = 0;
  int calls = 1;
  while (sim.next(batch)) {
    ++calls;
    maxRetained = std::max(maxRetained, sim.retainedItems());
    maxTruth = std::max(maxTruth, batch.truth.size());
    maxPackets = std::max(maxPackets, batch.packets.size());
    batch.clear();
  }
  EXPECT_GT(calls, 40);
  // A block is about 65 s at NBR: 1650 samples, 65 science packets, ~16 sun pulses, 2 attitudes.
  EXPECT_LT(maxTruth, 1700u);
  EXPECT_LT(maxPackets, 100u);
  // Pulses within a minute or so of the block, and the truth of one packet being filled.
  EXPECT_LT(maxRetained, 80u);
  EXPECT_EQ(sim.counters().samples, 3600u * 25);
}

TEST(StreamSimulator, SameSeedSameStreamOtherSeedOtherStream) {
  ScenarioSpec s = busyScenario();
  s.durationS = 60.0;
  s.attitude.changes.clear();
  s.dcField.reversal.reset();
  s.telemetry.packetLossProbability = 0.02;
  const SimRun a = runAll(s), b = runAll(s);
  ASSERT_EQ(a.packets.size(), b.packets.size());
  for (std::size_t i = 0; i < a.packets.size(); ++i) {
    EXPECT_EQ(a.packets[i].bytes, b.packets[i].bytes);
    EXPECT_EQ(a.packets[i].lost, b.packets[i].lost);
  }
  ASSERT_EQ(a.truth.size(), b.truth.size());
  for (std::size_t i = 0; i < a.truth.size(); ++i)
    EXPECT_EQ(a.truth[i].voltsScs, b.truth[i].voltsScs);
  s.seed = 43;
  const SimRun c = runAll(s);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < std::min(a.packets.size(), c.packets.size()); ++i)
    differ += a.packets[i].bytes != c.packets[i].bytes ? 1 : 0;
  EXPECT_GT(differ, a.packets.size() / 2);
}

TEST(StreamSimulator, WaveGeometryAndPolarisation) {
  ScenarioSpec s;
  s.dcField.levelGseNt = {0.0, 0.0, 20.0};  // b0 = GSE Z
  WaveSpec w;
  w.amplitudeNt = 2.0;
  w.polarisation = Polarisation::kRight;
  s.waves = {w};
  w.polarisation = Polarisation::kLeft;
  s.waves.push_back(w);
  w.polarisation = Polarisation::kLinear;
  w.thetaKbDeg = 90.0;  // k along GSE X (azimuth reference), oscillation along b0
  s.waves.push_back(w);
  const FieldModel f(s, 90.0);
  const auto& g = f.waves();
  // RIGHT: e1 cos + e2 sin with (e1, e2, b0) right-handed: X then Y (counter-clockwise about +Z).
  EXPECT_NEAR((g[0].amplitude - Eigen::Vector3cd(2.0, std::complex<double>(0, -2.0), 0.0)).norm(),
              0.0, 1e-12);
  EXPECT_NEAR((g[1].amplitude - Eigen::Vector3cd(2.0, std::complex<double>(0, 2.0), 0.0)).norm(),
              0.0, 1e-12);
  EXPECT_NEAR((g[2].amplitude - Eigen::Vector3cd(0.0, 0.0, 2.0)).norm(), 0.0, 1e-12);
}

// The field vector of a RIGHT wave turns in the electrons' sense about B0 (b x db/dt along +b0),
// a LEFT one the other way, whatever the direction of B0 and of k.
TEST(FieldModel, CircularWavesTurnInTheirSenseAboutB0) {
  for (const Eigen::Vector3d& b0 :
       {Eigen::Vector3d(3.0, -4.0, 12.0), Eigen::Vector3d(-5.0, 2.0, -1.0)}) {
    for (double theta : {0.0, 40.0, 140.0}) {
      for (Polarisation pol : {Polarisation::kRight, Polarisation::kLeft}) {
        ScenarioSpec s;
        s.dcField.levelGseNt = b0;
        WaveSpec w;
        w.frequencyHz = 1.0;
        w.polarisation = pol;
        w.thetaKbDeg = theta;
        w.phiDeg = 33.0;
        s.waves = {w};
        const FieldModel f(s, 90.0);
        const Eigen::Vector3d a = f.wavesGse(0.2, 90.0), b = f.wavesGse(0.2001, 90.0);
        const double sense = a.cross(b).dot(b0);
        EXPECT_EQ(sense > 0.0, pol == Polarisation::kRight) << "theta " << theta;
      }
    }
  }
}

// FGM vectors (ICD 10) from the truth: through the encoder, the ground's front end (every packet
// accepted, no gap, no time step) and the decoder, each vector is the simulated field at its time
// (the STAFF truth, same instants at 25 Hz) with the planted errors: gain, offset, a rotation about
// the spin axis, a timing error (one sample on x), noise of the rms given.
TEST(StreamSimulator, FgmVectorsCarryTheFieldAndThePlantedErrors) {
  for (const bool planted : {false, true}) {
    ScenarioSpec s = busyScenario();
    s.turbulence.fMaxHz = 10.0;  // inside the FGM band (0.45 x 25 Hz) as in STAFF's
    s.fgm.enabled = true;
    s.fgm.periodUs = 40'000;
    if (planted) {
      s.fgm.gainError = {0.015, -0.01, 0.02};
      s.fgm.offsetNt = {1.0, -2.0, 0.5};
      s.fgm.spinPhaseErrorDeg = 2.0;
      s.fgm.timingErrorS = {0.04, 0.0, 0.0};
      s.fgm.noiseRmsNt = {0.01, 0.02, 0.0};
    }
    const SimRun r = runAll(s);
    EXPECT_EQ(r.counters.fgmVectors, 150u * 25);
    EXPECT_EQ(r.counters.fgmPackets, 150u);
    std::map<core::Tt2000Ns, const TruthSample*> truth;
    for (const TruthSample& t : r.truth) truth[t.time] = &t;
    frames::AttitudeHistory att;
    att.add(s.start - 86400 * core::kNsPerSecond, 95.0, -61.0);
    att.add(s.start + 70 * core::kNsPerSecond, 97.0, -60.0);
    const double e = 2.0 * std::numbers::pi / 180.0;
    Eigen::Matrix3d rz;
    rz << std::cos(e), -std::sin(e), 0.0, std::sin(e), std::cos(e), 0.0, 0.0, 0.0, 1.0;

    telemetry::TelemetryFrontEnd fe(telemetry::ApidMap::defaults());
    std::vector<telemetry::FrontEndItem> items;
    for (const SimPacket& p : r.packets)
      if (!p.lost) fe.push(p.bytes, items);
    fe.flush(items);
    EXPECT_EQ(fe.counters().rejectedTotal(), 0u);
    EXPECT_EQ(fe.counters().accepted[3], 150u);
    EXPECT_EQ(fe.counters().timeSteps[3], 0u);
    EXPECT_EQ(fe.counters().fgmVectors, 150u * 25);
    std::array<double, 3> sum{}, sum2{};
    int compared = 0;
    for (const auto& it : items) {
      const auto* f = std::get_if<telemetry::FgmPacket>(&it);
      if (!f) continue;
      EXPECT_EQ(f->spacecraft, 3);
      EXPECT_EQ(f->periodUs, 40'000u);
      for (int k = 0; k < f->n; ++k) {
        const core::Tt2000Ns t = f->vectorTime(k);
        for (int a = 0; a < 3; ++a) {
          const core::Tt2000Ns at = t + (a == 0 && planted ? 40'000'000 : 0);
          const auto found = truth.find(at);
          if (found == truth.end()) continue;
          Eigen::Vector3d b = found->second->bGse.v;
          double expect = b(a);
          if (planted) {
            const Eigen::Matrix3d m = att.sr2ToGse(at)->matrix();
            b = m * rz * m.transpose() * b;
            expect = (1.0 + s.fgm.gainError(a)) * b(a) + s.fgm.offsetNt(a);
          }
          const double d =
              static_cast<double>(f->b[static_cast<std::size_t>(k)][static_cast<std::size_t>(a)]) -
              expect;
          if (!planted) {
            EXPECT_NEAR(d, 0.0, 1e-5) << t << " " << a;  // binary32 of ~50 nT
          }
          sum[a] += d;
          sum2[a] += d * d;
          if (a == 0) ++compared;
        }
      }
    }
    ASSERT_GT(compared, 3700);
    for (int a = 0; a < 3; ++a) {
      const double mean = sum[a] / compared, rms = std::sqrt(sum2[a] / compared - mean * mean);
      const double want = planted ? s.fgm.noiseRmsNt(a) : 0.0;
      EXPECT_NEAR(mean, 0.0, 4.0 * want / std::sqrt(compared) + 1e-5) << a;
      EXPECT_NEAR(rms, want, 0.05 * want + 1e-5) << a;
    }
  }
}

TEST(ScenarioSpec, InvalidValuesNameTheFieldAndTheFix) {
  auto expectField = [](const ScenarioSpec& s, const std::string& field) {
    try {
      s.validate();
      ADD_FAILURE() << "accepted, expected an error on " << field;
    } catch (const core::ConfigError& e) {
      EXPECT_EQ(e.field(), field);
      EXPECT_FALSE(e.fix().empty());
    }
  };
  ScenarioSpec s;
  s.start = *core::parseUtcIso("2001-01-01T00:00:00Z");
  EXPECT_NO_THROW(s.validate());
  ScenarioSpec b = s;
  b.spacecraft = 5;
  expectField(b, "spacecraft");
  b = s;
  b.spin.periodS = 0.1;
  expectField(b, "spin.period_s");
  b = s;
  b.spin.jitterRmsS = 0.1;
  expectField(b, "spin.jitter_rms_s");
  b = s;
  b.waves.resize(2);
  b.waves[1].frequencyHz = 95.0;  // NBR oversampled 8 x 25 Hz: limit 90 Hz
  expectField(b, "waves[1].frequency_hz");
  b = s;
  b.rateChanges = {{30.0, core::BitRate::kHbr}, {20.0, core::BitRate::kNbr}};
  expectField(b, "rate_changes[1].at_s");
  b = s;
  b.telemetry.compression = telemetry::Compression::kCoarseDelta12;
  b.telemetry.coarseShift = 5;
  expectField(b, "telemetry.coarse_shift");
  b = s;
  b.fgm.enabled = true;
  b.fgm.periodUs = 0;
  expectField(b, "fgm.period_us");
  b = s;
  b.fgm.enabled = true;
  b.fgm.vectorsPerPacket = 2049;
  expectField(b, "fgm.vectors_per_packet");
  b = s;
  b.fgm.enabled = true;
  b.fgm.gainError = {0.0, -1.0, 0.0};
  expectField(b, "fgm.gain_error");
  b = s;
  b.fgm.enabled = true;
  b.fgm.timingErrorS = {0.0, 0.0, 2.0};
  expectField(b, "fgm.timing_error_s");
  b = s;
  b.fgm.enabled = true;
  b.fgm.noiseRmsNt = {-0.1, 0.0, 0.0};
  expectField(b, "fgm.noise_rms_nt");
  b = s;
  b.fgm.enabled = false;
  b.fgm.periodUs = 0;  // no fgm section: not looked at
  EXPECT_NO_THROW(b.validate());
}

}  // namespace
}  // namespace staff::simulation
