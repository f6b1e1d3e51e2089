// The monitors on `staff sim` streams with known truth, through the real front end and pipeline
// (issue 18 acceptance): the STAFF-FGM cross-calibration recovers a planted gain and phase error by
// its 1 h statistics and finds none when none is planted; the SVD polarisation of right, left and
// linear waves; the noise monitor flags a 50 Hz line and a noise increase within one interval and
// nothing on clean streams; the spectral matrix's trace is the spectra topic's PSD sum.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <numbers>

#include "daemon/MessageBuilder.hpp"
#include "monitors/CrossCalibration.hpp"
#include "monitors/NoiseFloorMonitor.hpp"
#include "monitors/SimulatedStream.hpp"
#include "monitors/SpectralMatrix.hpp"
#include "monitors/SvdPolarisation.hpp"

namespace staff::monitors {
namespace {

using testing::DcPicker;
using testing::FgmErrors;
using testing::FgmFromTruth;
using testing::runScenario;
using testing::toSr2Sample;

constexpr core::Tt2000Ns kNsPerS = 1'000'000'000;

// Hours of the cross-calibration runs: 1 by default (about 5 s here); STAFF_XCAL_HOURS=24 runs the
// issue's 24 h case (about 2 min).
double xcalHours() {
  const char* v = std::getenv("STAFF_XCAL_HOURS");
  const double h = v ? std::atof(v) : 1.0;
  return h > 0.0 ? h : 1.0;
}

simulation::ScenarioSpec xcalScenario(double durationS) {
  simulation::ScenarioSpec s;
  s.name = "xcal";
  s.spacecraft = 2;
  s.durationS = durationS;
  s.start = *core::parseUtcIso("2001-02-24T21:00:00Z");
  s.seed = 24;
  s.spin.periodS = 4.0;
  s.attitude.raDeg = 35.0;
  s.attitude.decDeg = 62.0;
  s.attitude.packetIntervalS = 60.0;
  // B_perp from about 40 to 80 nT as the field turns (0.03 deg/s: 108 deg per hour), so that the
  // statistics see every phase.
  s.dcField.levelGseNt = {45.0, -40.0, 20.0};
  s.dcField.rotationRateDegPerS = 0.03;
  s.dcField.rotationAxisGse = {0.2, 0.4, 1.0};
  // The waveform bands' signals: paper 9.3.3 (about 1 Hz) and 9.3.4 (about 6 Hz).
  simulation::WaveSpec w1;
  w1.name = "1hz";
  w1.frequencyHz = 1.0;
  w1.amplitudeNt = 2.0;
  w1.thetaKbDeg = 60.0;
  w1.oscillationAngleDeg = 30.0;
  s.waves.push_back(w1);
  simulation::WaveSpec w6 = w1;
  w6.name = "6hz";
  w6.frequencyHz = 6.0;
  w6.amplitudeNt = 0.5;
  w6.phiDeg = 120.0;
  s.waves.push_back(w6);
  return s;
}

struct XcalRun {
  std::vector<DcComparison> dc;
  std::vector<BandComparison> bands;
  XcalStatistics hour, day;
  std::array<XcalStatistics, 2> bandHour;
  std::uint64_t selected = 0;
  // Over the selected estimates: STAFF's B_perp against the simulation's DC field at the estimate's
  // time (what STAFF itself gets wrong), and the monitor's ratio against that (what it adds).
  double staffOverTruth = 0.0, ratioOverStaffTruth = 0.0, staffPhaseMinusTruthDeg = 0.0;
  std::size_t truthCompared = 0;
};

XcalRun runXcal(const simulation::ScenarioSpec& spec, const FgmErrors& errors) {
  CrossCalibrationConfig cfg;
  CrossCalibration xc(cfg);
  FgmFromTruth fgm(spec, errors);
  DcPicker picker(cfg.cadenceS);
  XcalRun run;
  std::vector<StaffDcEstimate> dc;
  std::vector<FgmVector> fv;
  std::vector<Sr2Sample> wf;
  std::vector<DcComparison> out(8192);
  std::vector<BandComparison> bands(64);
  auto collect = [&](std::size_t written, const FrameInputs* frames) {
    for (std::size_t i = 0; frames && i < written; ++i) {
      const DcComparison& d = out[i];
      if (d.verdict != DcVerdict::kSelected) continue;
      const FgmSr2 truth = fgmToSr2(fgm.dcTruthAt(d.time), *frames);
      const double bPerp = std::hypot(truth.spinPlane.x(), truth.spinPlane.y());
      const double phase =
          std::atan2(truth.spinPlane.y(), truth.spinPlane.x()) * 180.0 / std::numbers::pi;
      run.staffOverTruth += d.staffBPerpNt / bPerp;
      run.ratioOverStaffTruth += d.ratio / (d.staffBPerpNt / bPerp);
      run.staffPhaseMinusTruthDeg += std::remainder(d.staffPhaseDeg - phase, 360.0);
      ++run.truthCompared;
    }
    run.dc.insert(run.dc.end(), out.begin(), out.begin() + static_cast<std::ptrdiff_t>(written));
    const std::size_t nb = xc.takeBands(bands);
    run.bands.insert(run.bands.end(), bands.begin(),
                     bands.begin() + static_cast<std::ptrdiff_t>(nb));
  };
  runScenario(spec, [&](const pipeline::PipelineOutput& po, const FrameInputs& frames) {
    if (po.samples.empty()) return;
    // FGM reaches the ground ahead of STAFF's calibrated output (which waits Nkern/2 samples).
    fv.clear();
    fgm.makeUntil(po.samples.back().time + 10 * kNsPerS, fv);
    xc.addFgm(fv, fgm.periodS(), frames);
    dc.clear();
    wf.clear();
    for (const auto& s : po.samples) {
      picker.add(s, dc);
      wf.push_back(toSr2Sample(s));
    }
    xc.addStaffWaveform(wf, 25.0);
    collect(xc.process(dc, out).written, &frames);
  });
  collect(xc.flush(out).written, nullptr);
  if (run.truthCompared > 0) {
    run.staffOverTruth /= static_cast<double>(run.truthCompared);
    run.ratioOverStaffTruth /= static_cast<double>(run.truthCompared);
    run.staffPhaseMinusTruthDeg /= static_cast<double>(run.truthCompared);
  }
  run.hour = xc.dcStatistics(0);
  run.day = xc.dcStatistics(1);
  for (std::size_t b = 0; b < 2; ++b) run.bandHour[b] = xc.bandStatistics(b, 0);
  run.selected = xc.verdictCount(DcVerdict::kSelected);
  return run;
}

void printXcal(const char* name, const XcalRun& r) {
  std::printf(
      "%s: %zu estimates, %llu selected; 1 h ratio %.6f sigma %.2e n %llu, phase %+.4f deg sigma "
      "%.4f;"
      " 24 h ratio %.6f n %llu, phase %+.4f\n",
      name, r.dc.size(), static_cast<unsigned long long>(r.selected), r.hour.ratio.mean,
      r.hour.ratio.sigma, static_cast<unsigned long long>(r.hour.ratio.count), r.hour.phaseDeg.mean,
      r.hour.phaseDeg.sigma, r.day.ratio.mean, static_cast<unsigned long long>(r.day.ratio.count),
      r.day.phaseDeg.mean);
  std::printf(
      "  STAFF B_perp / truth %.6f, phase - truth %+.4f deg (the calibration's own); monitor ratio "
      "/"
      " (STAFF / truth) %.6f over %zu estimates\n",
      r.staffOverTruth, r.staffPhaseMinusTruthDeg, r.ratioOverStaffTruth, r.truthCompared);
  for (std::size_t b = 0; b < 2; ++b)
    std::printf("  band %zu (1 h): ratio %.5f sigma %.1e n %llu, phase %+.3f deg sigma %.3f\n", b,
                r.bandHour[b].ratio.mean, r.bandHour[b].ratio.sigma,
                static_cast<unsigned long long>(r.bandHour[b].ratio.count),
                r.bandHour[b].phaseDeg.mean, r.bandHour[b].phaseDeg.sigma);
}

// Issue 18: "a planted 1.5 % gain error and 2 deg phase error between FGM and STAFF are recovered
// by the 1 h statistics within 0.1 % and 0.1 deg". FGM reads 1.015 x the field turned by -2 deg
// about the spin axis, 2 ms late: STAFF / FGM = 1 / 1.015, STAFF - FGM = +2 deg; in the bands the
// ratio is the same and the phase 360 f 2 ms (the rotation does not change a band's phase).
TEST(MonitorStreams, CrossCalibrationRecoversAPlantedGainAndPhaseError) {
  const double hours = xcalHours();
  const auto spec = xcalScenario(hours * 3600.0);
  FgmErrors e;
  e.gain = 1.015;
  e.rotationAboutSpinDeg = 2.0;
  e.timingS = 0.002;
  const XcalRun r = runXcal(spec, e);
  printXcal("planted", r);
  ASSERT_GT(r.hour.ratio.count,
            3300u);  // a whole hour at 1 s, but for the edges and the first estimate
  EXPECT_NEAR(r.hour.ratio.mean * 1.015, 1.0, 1e-3);
  EXPECT_NEAR(r.hour.phaseDeg.mean, 2.0, 0.1);
  // The bands: 1 Hz (0.72 deg) and 6 Hz (4.32 deg).
  for (std::size_t b = 0; b < 2; ++b) {
    const double f = b == 0 ? 1.0 : 6.0;
    ASSERT_GE(r.bandHour[b].ratio.count, 50u) << "band " << b;
    EXPECT_NEAR(r.bandHour[b].ratio.mean * 1.015, 1.0, 5e-3) << "band " << b;
    EXPECT_NEAR(r.bandHour[b].phaseDeg.mean, 360.0 * f * 0.002, 0.2) << "band " << b;
  }
}

// "With no planted error the 24 h mean ratio is 1 within 0.05 %" (the brief: ratio 1 within 0.05
// %): the whole run's statistics (1 h by default, STAFF_XCAL_HOURS=24 for the day).
TEST(MonitorStreams, CrossCalibrationWithoutPlantedErrorGivesRatioOne) {
  const double hours = xcalHours();
  const auto spec = xcalScenario(hours * 3600.0);
  const XcalRun r = runXcal(spec, FgmErrors{});
  printXcal("none", r);
  const XcalStatistics& s = hours >= 24.0 ? r.day : r.hour;
  ASSERT_GT(s.ratio.count, static_cast<std::uint64_t>(3300 * std::min(hours, 24.0)));
  EXPECT_NEAR(s.ratio.mean, 1.0, 5e-4);
  EXPECT_NEAR(s.phaseDeg.mean, 0.0, 0.05);
  // What is left is STAFF's own DC-field error against the truth, not the monitor's: its ratio
  // equals STAFF / truth to 2e-5 (FGM noise of 10 pT/sqrt(Hz) averaged over 1 s is 1e-4 of 70 nT
  // per estimate, 2e-6 over an hour), and the phase likewise.
  EXPECT_NEAR(r.ratioOverStaffTruth, 1.0, 2e-5);
  EXPECT_NEAR(s.ratio.mean, r.staffOverTruth, 2e-5);
  EXPECT_NEAR(s.phaseDeg.mean, r.staffPhaseMinusTruthDeg, 2e-3);
  for (std::size_t b = 0; b < 2; ++b) {
    EXPECT_NEAR(r.bandHour[b].ratio.mean, 1.0, 5e-3) << "band " << b;
    EXPECT_NEAR(r.bandHour[b].phaseDeg.mean, 0.0, 0.2) << "band " << b;
  }
}

// The spectra topic itself: MessageBuilder's Spectrum messages (what staffd publishes).
class SpectraTap {
 public:
  explicit SpectraTap(int spacecraft)
      : builder_(spacecraft, transport::OutputSpec{}, {}, sequencer_) {}
  void add(const pipeline::PipelineOutput& po, std::vector<v1::Spectrum>& out) {
    messages_.clear();
    builder_.add(po, false, messages_);
    take(out);
  }
  void finish(std::vector<v1::Spectrum>& out) {
    messages_.clear();
    builder_.finish(messages_);
    take(out);
  }

 private:
  void take(std::vector<v1::Spectrum>& out) {
    for (const auto& m : messages_) {
      if (!m.topic.ends_with(".spectra.sr2")) continue;
      out.emplace_back();
      EXPECT_TRUE(out.back().ParseFromString(m.payload));
    }
  }
  transport::TopicSequencer sequencer_;
  transport::MessageBuilder builder_;
  std::vector<transport::OutgoingMessage> messages_;
};

PsdFrame frameOf(const v1::Spectrum& s, double spinPeriodS) {
  PsdFrame f;
  f.start = s.start_tt2000_ns();
  f.end = s.end_tt2000_ns();
  f.binHz = s.frequency_hz(1) - s.frequency_hz(0);
  f.psd[0] = std::span<const double>(s.psd_x_nt2_per_hz().data(),
                                     static_cast<std::size_t>(s.psd_x_nt2_per_hz_size()));
  f.psd[1] = std::span<const double>(s.psd_y_nt2_per_hz().data(),
                                     static_cast<std::size_t>(s.psd_y_nt2_per_hz_size()));
  f.psd[2] = std::span<const double>(s.psd_z_nt2_per_hz().data(),
                                     static_cast<std::size_t>(s.psd_z_nt2_per_hz_size()));
  f.segments = static_cast<int>(s.averaged_segments());
  f.spinPeriodS = spinPeriodS;
  return f;
}

// "Its trace equals the live spectra topic's PSD sum": the SR2 samples of a simulated stream
// through MessageBuilder (the spectra topic: one 256-point Welch segment per spectrum at NBR) and
// through a SpectralMatrix of one segment per cell with the same overlap and rejection: every valid
// cell is the next spectrum, and its trace is that spectrum's PSD sum at every bin to rounding.
TEST(MonitorStreams, SpectralMatrixTraceIsTheSpectraTopicsPsdSum) {
  auto spec = xcalScenario(150.0);
  SpectraTap tap(spec.spacecraft);
  std::vector<v1::Spectrum> spectra;
  SpectralMatrixConfig c;
  c.averages = 1;
  c.minAverages = 1;
  SpectralMatrix sm(c);
  std::vector<std::vector<double>> traces;
  std::vector<Sr2Sample> wf;
  runScenario(spec, [&](const pipeline::PipelineOutput& po, const FrameInputs&) {
    tap.add(po, spectra);
    wf.clear();
    for (const auto& s : po.samples) wf.push_back(toSr2Sample(s));
    std::span<const Sr2Sample> rest(wf);
    while (!rest.empty()) {
      const auto r = sm.process(rest);
      rest = rest.subspan(r.consumed);
      if (!r.cellReady || !sm.cell().valid) continue;
      traces.emplace_back();
      for (const auto& m : sm.cell().matrices) traces.back().push_back(m.trace().real());
    }
  });
  tap.finish(spectra);
  ASSERT_GE(spectra.size(), 25u);
  ASSERT_GE(traces.size(), spectra.size());  // the topic's last partial interval is not a cell
  double worst = 0.0;
  for (std::size_t i = 0; i < spectra.size(); ++i) {
    const v1::Spectrum& s = spectra[i];
    ASSERT_EQ(s.averaged_segments(), 1u) << i;
    ASSERT_EQ(static_cast<std::size_t>(s.frequency_hz_size()), traces[i].size());
    for (int k = 0; k < s.frequency_hz_size(); ++k) {
      const double sum = s.psd_x_nt2_per_hz(k) + s.psd_y_nt2_per_hz(k) + s.psd_z_nt2_per_hz(k);
      worst = std::max(worst, std::abs(traces[i][static_cast<std::size_t>(k)] - sum) / sum);
    }
  }
  std::printf("%zu spectra: worst |trace - PSD sum| / PSD sum %.2e\n", spectra.size(), worst);
  EXPECT_LT(worst, 1e-12);
}

// Issue 18: "a right-hand circularly polarised wave at theta_kB = 30 deg gives ellipticity >= 0.95
// with the right sense, theta_kB within 2 deg, planarity >= 0.9; a linearly polarised wave gives
// |ellipticity| <= 0.05; a left-hand wave the opposite sense." Three waves in one stream (2 Hz
// right, 4 Hz left, both at theta_kB 30 deg; 6 Hz linear), the sensor noise on, through the
// pipeline; B0 from FGM-like vectors (the truth) rotated into SR2, the Sun from the attitude.
TEST(MonitorStreams, PolarisationOfRightLeftAndLinearWaves) {
  simulation::ScenarioSpec s;
  s.spacecraft = 3;
  s.durationS = 240.0;
  s.start = *core::parseUtcIso("2007-03-26T07:20:00Z");
  s.seed = 8;
  s.attitude.raDeg = 80.0;
  s.attitude.decDeg = -60.0;
  s.dcField.levelGseNt = {30.0, 25.0, -40.0};
  struct W {
    double f;
    simulation::Polarisation pol;
    double phiDeg;
  };
  for (const W& w : {W{2.0, simulation::Polarisation::kRight, 40.0},
                     W{4.0, simulation::Polarisation::kLeft, -120.0},
                     W{6.0, simulation::Polarisation::kLinear, 70.0}}) {
    simulation::WaveSpec ws;
    ws.frequencyHz = w.f;
    ws.amplitudeNt = 0.3;
    ws.polarisation = w.pol;
    ws.thetaKbDeg = 30.0;
    ws.phiDeg = w.phiDeg;
    ws.oscillationAngleDeg = 20.0;
    s.waves.push_back(ws);
  }
  FgmFromTruth fgm(s, FgmErrors{});
  SpectralMatrix sm(SpectralMatrixConfig{});
  SvdPolarisation svd({});
  std::vector<WaveParameters> params(static_cast<std::size_t>(sm.bins()));
  std::vector<Sr2Sample> wf;
  std::vector<FgmVector> fv;
  int cells = 0;
  runScenario(s, [&](const pipeline::PipelineOutput& po, const FrameInputs& frames) {
    wf.clear();
    for (const auto& x : po.samples) wf.push_back(toSr2Sample(x));
    std::span<const Sr2Sample> rest(wf);
    while (!rest.empty()) {
      const auto r = sm.process(rest);
      rest = rest.subspan(r.consumed);
      if (!r.cellReady || !sm.cell().valid) continue;
      // B0: the FGM vectors of the cell averaged in SR2.
      const SpectralMatrix::Cell& cell = sm.cell();
      Eigen::Vector3d b0 = Eigen::Vector3d::Zero();
      int n = 0;
      for (core::Tt2000Ns t = cell.start; t < cell.end; t += 44'643'000) {
        const FgmSr2 v = fgmToSr2(fgm.truthAt(t), frames);
        if (v.verdict == FgmVerdict::kOk) b0 += v.b.v, ++n;
      }
      ASSERT_GT(n, 0);
      const PolarisationGeometry g{core::Vec3<core::frame::Sr2>(b0 / n),
                                   sunDirectionSr2(frames.attitude, (cell.start + cell.end) / 2)};
      svd.process(cell.matrices, cell.binHz, g, params);
      ++cells;
      for (std::size_t w = 0; w < 3; ++w) {
        // The wave's bin: the largest trace within a bin of its frequency.
        const double f = 2.0 * static_cast<double>(w + 1);
        std::size_t k = static_cast<std::size_t>(std::lround(f / cell.binHz));
        for (std::size_t j : {k - 1, k + 1})
          if (params[j].psdTraceNt2PerHz > params[k].psdTraceNt2PerHz) k = j;
        const WaveParameters& p = params[k];
        ASSERT_TRUE(p.analysed);
        std::printf(
            "cell %d, %.0f Hz (bin %.3f Hz): trace %.2e ellipticity %+.4f %s planarity %.4f theta "
            "%.2f phi %.2f\n",
            cells, f, p.frequencyHz, p.psdTraceNt2PerHz, p.ellipticity,
            polarisationSenseName(p.sense), p.planarity, p.thetaKbDeg, p.phiDeg);
        if (w == 2) {
          EXPECT_LE(std::abs(p.ellipticity), 0.05);
          continue;
        }
        const double sign = w == 0 ? 1.0 : -1.0;
        EXPECT_GE(sign * p.ellipticity, 0.95);
        EXPECT_EQ(p.sense, w == 0 ? PolarisationSense::kRight : PolarisationSense::kLeft);
        EXPECT_NEAR(p.thetaKbDeg, 30.0, 2.0);
        EXPECT_GE(p.planarity, 0.9);
        EXPECT_NEAR(std::remainder(p.phiDeg - (w == 0 ? 40.0 : -120.0), 360.0), 0.0, 2.0);
      }
    }
  });
  EXPECT_GE(cells, 3);  // 240 s: 46 s cells after the first 20 s
}

// Noise at the level of the sensitivity curve below 100 Hz: the simulator's input-referred sensor
// noise b_n(f) = 5e-6 sqrt(1 + (1000 Hz / f)^2) nT/sqrt(Hz) is 0.5 pT/sqrt(Hz) x 10 Hz / f there,
// the table's sensor column; the ADC and the filters are the simulator's own.
simulation::ScenarioSpec noiseScenario(core::BitRate rate, double durationS, core::Tt2000Ns start) {
  simulation::ScenarioSpec s;
  s.spacecraft = 4;
  s.rate = rate;
  s.durationS = durationS;
  s.start = start;
  s.seed = 31;
  s.dcField.levelGseNt = {20.0, -15.0, 10.0};
  s.sensorNoise.floorNtPerSqrtHz = 5e-6;
  s.sensorNoise.kneeHz = 1000.0;
  return s;
}

// Runs a scenario through the pipeline, the spectra topic and the monitor; returns the intervals
// judged as (start, any band flag, lines, first line's frequency).
struct NoiseJudged {
  core::Tt2000Ns start = 0;
  std::uint8_t flags = 0;
  std::size_t lines = 0;
  double lineHz = 0.0;
};
void runNoise(const simulation::ScenarioSpec& spec, NoiseFloorMonitor& m,
              std::vector<NoiseJudged>& out, bool flush) {
  SpectraTap tap(spec.spacecraft);
  std::vector<v1::Spectrum> spectra;
  double spinPeriod = std::numeric_limits<double>::quiet_NaN();
  auto feed = [&]() {
    for (const auto& sp : spectra) {
      if (!m.process(frameOf(sp, spinPeriod)).intervalReady) continue;
      NoiseJudged j;
      j.start = m.interval().start;
      for (const auto& b : m.interval().bands) j.flags |= b.flags;
      j.lines = m.interval().lines.size();
      if (j.lines) j.lineHz = m.interval().lines[0].frequencyHz;
      std::printf("  %s +%4.0f s: %2d frames, ratio x/y/z per band:",
                  core::bitRateName(m.config().rate).data(),
                  static_cast<double>(j.start - spec.start) * 1e-9, m.interval().frames);
      for (const auto& b : m.interval().bands)
        std::printf(" %.2f/%.2f/%.2f", b.ratio[0], b.ratio[1], b.ratio[2]);
      std::printf(" flags 0x%02x lines %zu %.2f Hz\n", j.flags, j.lines, j.lineHz);
      out.push_back(j);
    }
    spectra.clear();
  };
  runScenario(spec, [&](const pipeline::PipelineOutput& po, const FrameInputs&) {
    if (!po.samples.empty() && std::isfinite(po.samples.back().spinPeriodS))
      spinPeriod = po.samples.back().spinPeriodS;
    tap.add(po, spectra);
    feed();
  });
  tap.finish(spectra);
  feed();
  if (flush && m.flush().intervalReady)
    out.push_back({m.interval().start, 0, m.interval().lines.size(), 0.0});
}

// Issue 18: "The noise monitor flags ... a 3x noise increase within one interval, and nothing on a
// clean stream." 10 min clean at NBR, then the same noise 3x in PSD (sqrt(3) in amplitude): nothing
// until the increase, the first interval after it flagged (excess and increase).
TEST(MonitorStreams, NoiseIncreaseFlaggedAndCleanStreamNot) {
  const core::Tt2000Ns t0 = *core::parseUtcIso("2003-05-01T00:00:00Z");
  NoiseFloorMonitor m({}, SensitivityCurve::load(std::string(STAFF_SOURCE_DIR) +
                                                 "/config/sensitivity/staff-sc-sensitivity.csv"));
  std::vector<NoiseJudged> clean, raised;
  runNoise(noiseScenario(core::BitRate::kNbr, 600.0, t0), m, clean, false);
  auto louder = noiseScenario(core::BitRate::kNbr, 240.0, t0 + 600 * kNsPerS);
  louder.sensorNoise.scale = std::sqrt(3.0);
  louder.seed = 32;
  runNoise(louder, m, raised, true);
  ASSERT_GE(clean.size(), 9u);
  for (const auto& j : clean) {
    EXPECT_EQ(j.flags, 0) << (j.start - t0) / kNsPerS;
    EXPECT_EQ(j.lines, 0u) << (j.start - t0) / kNsPerS << " s: " << j.lineHz << " Hz";
  }
  // Intervals are aligned to minutes of TT2000 (64.184 s ahead of UTC here): the one holding the
  // change may go either way; the first one wholly after it is flagged.
  const core::Tt2000Ns change = t0 + 600 * kNsPerS;
  const auto after = std::find_if(raised.begin(), raised.end(),
                                  [&](const NoiseJudged& j) { return j.start >= change; });
  ASSERT_NE(after, raised.end());
  EXPECT_LT(after->start - change, 60 * kNsPerS);
  EXPECT_EQ(after->flags & (kExcessX | kExcessY | kExcessZ), kExcessX | kExcessY | kExcessZ);
  EXPECT_EQ(after->flags & (kIncreaseX | kIncreaseY | kIncreaseZ),
            kIncreaseX | kIncreaseY | kIncreaseZ);
}

// Issue 18: "flags a planted 50 Hz line within one interval". HBR, the curve's noise, a 2 pT
// linear 50 Hz wave from 3 min on: no line before, one at 50 Hz from the interval holding the
// onset.
TEST(MonitorStreams, FiftyHertzLineFlaggedAndCleanStreamNot) {
  auto s = noiseScenario(core::BitRate::kHbr, 360.0, *core::parseUtcIso("2003-05-01T00:00:00Z"));
  simulation::WaveSpec line;
  line.name = "power line";
  line.frequencyHz = 50.0;
  line.amplitudeNt = 0.002;
  line.thetaKbDeg = 70.0;
  line.startS = 180.0;
  s.waves.push_back(line);
  NoiseFloorConfig c;
  c.rate = core::BitRate::kHbr;
  NoiseFloorMonitor m(c, SensitivityCurve::load(std::string(STAFF_SOURCE_DIR) +
                                                "/config/sensitivity/staff-sc-sensitivity.csv"));
  std::vector<NoiseJudged> j;
  runNoise(s, m, j, false);
  ASSERT_GE(j.size(), 5u);
  // Intervals (minutes of TT2000) ending before the onset: no line; from the first that holds it on
  // (this one is 58 of its 60 s after it): the line.
  int found = 0;
  for (const auto& i : j) {
    const double at = static_cast<double>(i.start - s.start) * 1e-9;
    EXPECT_EQ(i.flags, 0) << at;
    if (at + 60.0 <= 180.0) {
      EXPECT_EQ(i.lines, 0u) << at << " s: " << i.lineHz << " Hz";
    } else {
      EXPECT_EQ(i.lines, 1u) << at;
      EXPECT_NEAR(i.lineHz, 50.0, 450.0 / 1024) << at;
      ++found;
    }
  }
  EXPECT_GE(found, 3);
}

}  // namespace
}  // namespace staff::monitors
