// issue 15, end to end through the tools: `staff sim` streams calibrated by `staff calibrate` with
// the caa and staff presets. (1) Steady sinusoids per SCS axis (`--frame scs`, sinusoid_comb)
// against the truth rotated back to the sensor axes. (2) Fast changes of B0 (b0_fast_changes)
// against the physically right reference: the true SR2 field, B0 included, band-passed to
// [f_cut, f_max]. Both print their figures (docs/calibration.md 9, 10 quote them).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <numbers>
#include <string>
#include <vector>

#include "CliTestSupport.hpp"
#include "calibration/CalibrationParams.hpp"
#include "calibration/Fft.hpp"
#include "calibration/InstrumentModel.hpp"
#include "core/QualityFlags.hpp"
#include "frames/FrameChain.hpp"

namespace {

namespace fs = std::filesystem;
using staff::testing::Csv;
using staff::testing::run;
using staff::testing::workDir;
constexpr double kDeg = 180.0 / std::numbers::pi;
const std::string kCli = STAFF_CLI;
const std::string kSource = STAFF_SOURCE_DIR;
constexpr staff::core::QualityFlags kUnusable = staff::core::kEdge | staff::core::kNoSpinFit |
                                                staff::core::kSpinPhaseExtrapolated |
                                                staff::core::kNoSpinModel;

// Simulates `scenario` once per test binary run and calibrates it with each preset in `frame`.
struct Stream {
  fs::path dir;
  std::map<std::string, fs::path> calibrated;  // preset -> CSV
  fs::path truth;
};

Stream simulateAndCalibrate(const std::string& scenario, const std::string& frame,
                            const std::vector<std::string>& presets) {
  Stream s;
  s.dir = workDir(scenario + "_" + frame);
  s.truth = s.dir / "truth.csv";
  const fs::path dwp = s.dir / "stream.dwp";
  EXPECT_EQ(run(kCli + " sim " + kSource + "/config/scenarios/" + scenario + ".textproto --out " +
                    dwp.string() + " --truth " + s.truth.string() + " --quiet",
                s.dir / "sim.err"),
            0);
  for (const std::string& preset : presets) {
    const fs::path out = s.dir / (preset + ".csv");
    const std::string cmd = kCli + " calibrate " + dwp.string() + " --config " + kSource +
                            "/config/staffd.textproto --preset " + preset + " --frame " + frame +
                            " --out " + out.string() + " --quiet";
    EXPECT_EQ(run(cmd, s.dir / "calibrate.err"), 0) << cmd;
    s.calibrated[preset] = out;
  }
  return s;
}

// Amplitudes and phases of every line at once (a joint least-squares fit: lines 0.02 Hz apart leak
// into single-frequency fits over a few hundred seconds).
std::vector<std::complex<double>> lines(const std::vector<double>& t, const std::vector<double>& v,
                                        const std::vector<double>& f) {
  const auto m = static_cast<Eigen::Index>(2 * f.size());
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(m, m);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(m);
  Eigen::VectorXd basis(m);
  for (std::size_t i = 0; i < t.size(); ++i) {
    for (std::size_t k = 0; k < f.size(); ++k) {
      const double w = 2 * std::numbers::pi * f[k] * t[i];
      basis(static_cast<Eigen::Index>(2 * k)) = std::cos(w);
      basis(static_cast<Eigen::Index>(2 * k + 1)) = -std::sin(w);
    }
    a.selfadjointView<Eigen::Lower>().rankUpdate(basis);
    b += basis * v[i];
  }
  a = a.selfadjointView<Eigen::Lower>();
  const Eigen::VectorXd x = a.ldlt().solve(b);
  std::vector<std::complex<double>> out;
  for (std::size_t k = 0; k < f.size(); ++k)
    out.emplace_back(x(static_cast<Eigen::Index>(2 * k)), x(static_cast<Eigen::Index>(2 * k + 1)));
  return out;
}

struct Line {
  double hz;
  int axis;  // SCS 0 (axial, x) or 1, 2 (spin plane)
};

// The SCS lines of config/scenarios/sinusoid_comb.textproto: axial waves at their frequency on x,
// spin-plane waves at f -+ 0.25 Hz on y and z.
std::vector<Line> combLines(bool hbr) {
  const std::vector<double> axial =
      hbr ? std::vector<double>{0.5, 1.1, 3.7, 17.3, 61.1, 140.3, 199.7}
          : std::vector<double>{0.2, 0.3, 0.61, 1.3, 3.1, 6.7, 9.7};
  const std::vector<double> plane =
      hbr ? std::vector<double>{0.77, 5.3, 93.3, 180.7} : std::vector<double>{0.47, 0.53, 2.2, 8.3};
  std::vector<Line> out;
  for (double f : axial) out.push_back({f, 0});
  for (double f : plane)
    for (int axis : {1, 2}) {
      out.push_back({f - 0.25, axis});
      out.push_back({f + 0.25, axis});
    }
  return out;
}

// Every line frequency once (the spin-plane lines are on two axes), with the spin tone's.
std::vector<double> combFrequencies(bool hbr) {
  std::vector<double> f{0.25};
  for (const Line& l : combLines(hbr))
    if (std::find(f.begin(), f.end(), l.hz) == f.end()) f.push_back(l.hz);
  return f;
}

// Input-referred noise of the simulation on one line of a fit over `seconds`: sensor noise
// (3e-5 nT/sqrt(Hz), 1/f below 10 Hz, docs/simulation.md 2) and the ADC's quantisation (10 V /
// 65535 uniform, white up to fs/2), as the relative 1-sigma of a line of amplitude `nt`: sqrt(S /
// T) / A.
double noiseSigma(double f, double nt, double fs, double seconds, int spacecraft,
                  staff::core::BitRate rate, int axis) {
  const double sensor = 3e-5 * std::sqrt(1.0 + (10.0 / f) * (10.0 / f));
  const double lsb = 10.0 / 65535.0;
  const double adcVolts = lsb / std::sqrt(12.0) / std::sqrt(fs / 2.0);
  const double alpha = std::abs(staff::calibration::instrumentResponse(
      staff::calibration::InstrumentModelParams::unit(rate, spacecraft, axis), f));
  const double density = std::hypot(sensor, adcVolts / alpha);  // nT / sqrt(Hz), one-sided
  return density / std::sqrt(seconds) / nt;
}

TEST(EndToEnd, SinusoidsPerSensorAxis) {
  // caa beside staff only on request (each `staff calibrate` spends seconds planning its FFTs).
  const bool withCaa = std::getenv("STAFF_ACCURACY_CAA") != nullptr;
  const Stream s = simulateAndCalibrate(
      "sinusoid_comb", "scs",
      withCaa ? std::vector<std::string>{"caa", "staff"} : std::vector<std::string>{"staff"});
  const Csv truth(s.truth);
  std::map<std::int64_t, std::size_t> byTime;
  for (std::size_t i = 0; i < truth.rows.size(); ++i) byTime[truth.time[i]] = i;
  const staff::frames::FrameChain chain{staff::frames::FrameChainConfig{}};
  std::map<std::string, std::map<std::pair<bool, int>, std::vector<std::complex<double>>>> fitted;
  std::map<std::pair<bool, int>, std::vector<std::complex<double>>> truthLines;
  std::map<bool, double> span;
  for (const auto& [preset, path] : s.calibrated) {
    const Csv cal(path);
    for (bool hbr : {false, true}) {
      // The waves are steady in [45, 255] s (NBR) and [310, 530] s (HBR).
      const double lo = hbr ? 310.0 : 45.0, hi = hbr ? 530.0 : 255.0;
      std::vector<double> t;
      std::array<std::vector<double>, 3> c, w;
      const std::int64_t t0 = truth.time.front();
      for (std::size_t i = 0; i < cal.rows.size(); ++i) {
        const double ts = static_cast<double>(cal.time[i] - t0) * 1e-9;
        const auto q = static_cast<staff::core::QualityFlags>(cal.at(i, "quality"));
        const auto it = byTime.find(cal.time[i]);
        if (ts < lo || ts > hi || (q & kUnusable) || it == byTime.end()) continue;
        const std::size_t r = it->second;
        const Eigen::Vector3d sr2(truth.at(r, "bx_sr2_nt"), truth.at(r, "by_sr2_nt"),
                                  truth.at(r, "bz_sr2_nt"));
        const Eigen::Matrix3d toSr2 = chain.scsToSr2(truth.at(r, "spin_phase_deg") / kDeg).matrix();
        const Eigen::Vector3d scs = toSr2.transpose() * sr2;
        t.push_back(ts);
        for (int a = 0; a < 3; ++a) {
          c[a].push_back(cal.at(i, std::string("b") + "xyz"[a] + "_nt"));
          w[a].push_back(scs(a));
        }
      }
      span[hbr] = t.back() - t.front();
      const std::vector<double> f = combFrequencies(hbr);
      for (int a = 0; a < 3; ++a) {
        fitted[preset][{hbr, a}] = lines(t, c[a], f);
        truthLines[{hbr, a}] = lines(t, w[a], f);
      }
    }
  }
  for (bool hbr : {false, true}) {
    const auto rate = hbr ? staff::core::BitRate::kHbr : staff::core::BitRate::kNbr;
    const double fs = hbr ? 450.0 : 25.0;
    const auto all = combLines(hbr);
    const std::vector<double> f = combFrequencies(hbr);
    for (const Line& l : all) {
      const auto k = static_cast<std::size_t>(std::find(f.begin(), f.end(), l.hz) - f.begin());
      const auto zt = truthLines[{hbr, l.axis}][k];
      const double sigma = noiseSigma(l.hz, std::abs(zt), fs, span[hbr], 2, rate, l.axis);
      std::printf(
          "%s %7.2f Hz SCS %c (%.2f Hz from the spin), truth %.3f nT, noise 1-sigma %.4f%%:",
          hbr ? "HBR" : "NBR", l.hz, "xyz"[l.axis], std::abs(l.hz - 0.25), std::abs(zt),
          100 * sigma);
      for (const auto& [preset, unused] : s.calibrated) {
        const auto zc = fitted[preset][{hbr, l.axis}][k];
        const double amp = std::abs(zc) / std::abs(zt) - 1.0, ph = std::arg(zc / zt) * kDeg;
        std::printf("  %s %+.4f%% %+.4f deg", preset.c_str(), 100 * amp, ph);
        if (preset != "staff") continue;
        // The figures of the staff kernel (KernelDesign_test) plus 3 sigma of the simulation's
        // noise: 0.1 % / 0.1 deg from 0.75 Hz at HBR (0.5 Hz from f_spin, 4.5 cycles of the
        // difference in the 9.1 s window) and from 0.3 Hz at NBR, 0.5 % / 0.5 deg at HBR 0.5-0.52
        // Hz (the kernel's pass band start, 0.25 Hz from f_spin) and at NBR 0.2-0.28 Hz, where the
        // nearest lines are 0.03 Hz from f_spin: the NBR fit span (an 80 s Kaiser comb of windows,
        // 121 s in all) tells them from the spin tone to its leakage, below 0.1 % from 0.033 Hz
        // of f_spin on (docs/calibration.md 9).
        const bool separated = hbr ? l.hz >= 0.75 : l.hz >= 0.3 - 1e-9;
        const bool near = hbr ? std::abs(l.hz - 0.25) >= 0.25 - 1e-9 : l.hz >= 0.2 - 1e-9;
        if (!separated && !near) continue;
        const double bound = (separated ? 1e-3 : 5e-3) + 3 * sigma;
        EXPECT_LE(std::abs(amp), bound) << l.hz << " Hz SCS "
                                        << "xyz"[l.axis];
        EXPECT_LE(std::abs(ph), (separated ? 0.1 : 0.5) + 3 * sigma * kDeg) << l.hz << " Hz SCS "
                                                                            << "xyz"[l.axis];
      }
      std::printf("\n");
    }
  }
}

// One segment's true SR2 field through the band [fLo, fHi], zero-phase in the frequency domain,
// after the line through its first and last values is removed (so that the transform sees no step
// where the segment wraps around; a line has nothing above fLo but at its ends). fRamp > fLo: the
// staff kernel's band edge instead of a brick wall, a raised cosine from 0 at fLo to 1 at fRamp
// (a brick wall rings: its response to a ramp's corners lasts tens of seconds).
std::vector<double> bandPassed(const std::vector<double>& x, double fs, double fLo, double fHi,
                               double fRamp = 0.0) {
  const int n = static_cast<int>(x.size());
  staff::calibration::RealFft fft(n);
  staff::calibration::AlignedBuffer<double> time(x.size());
  staff::calibration::AlignedBuffer<std::complex<double>> spec(static_cast<std::size_t>(n / 2 + 1));
  for (int i = 0; i < n; ++i) time[i] = x[i] - (x.front() + (x.back() - x.front()) * i / (n - 1.0));
  fft.forward(time.data(), spec.data());
  for (int k = 0; k <= n / 2; ++k) {
    const double f = k * fs / n;
    if (f < fLo || f > fHi)
      spec[k] = 0.0;
    else if (f < fRamp)
      spec[k] *= 0.5 - 0.5 * std::cos(std::numbers::pi * (f - fLo) / (fRamp - fLo));
  }
  fft.inverse(spec.data(), time.data());
  std::vector<double> out(x.size());
  for (int i = 0; i < n; ++i) out[i] = time[i] / n;
  return out;
}

// issue 15 acceptance: a B0 change of 1000 nT in 40 s (tanh, peak 50 nT/s; linear, 25 nT/s with
// corners), in NBR and HBR, against the physically right reference: the true SR2 field, B0
// included, through the calibration's band [f_cut, f_max] - with a brick wall at f_cut (the
// issue's definition) and with the staff kernel's own band edge (a raised cosine from f_cut to its
// pass band start: the brick wall's ringing is not in any kernel) - and against the wave-only
// truth. Errors are the vector norm of calibrated minus reference SR2 (without DC) over the samples
// the pipeline does not mark unusable, from half a window before each change to half a window
// after it; also over those of them without SPIN_TONE_CHANGING.
TEST(FastFieldChanges, AgainstThePhysicalReference) {
  const Stream s = simulateAndCalibrate("b0_fast_changes", "sr2", {"caa", "staff"});
  const Csv truth(s.truth);
  std::map<std::int64_t, std::size_t> byTime;
  for (std::size_t i = 0; i < truth.rows.size(); ++i) byTime[truth.time[i]] = i;
  struct Change {
    const char* shape;
    double atS;  // from the segment start; 40 s long
  };
  const Change changes[] = {{"tanh", 80.0}, {"linear", 220.0}};
  std::map<std::string, std::map<std::string, double>> rmsDuring;  // preset -> "rate shape" -> nT
  const char* axes[3] = {"bx", "by", "bz"};
  for (const auto& [preset, path] : s.calibrated) {
    const Csv cal(path);
    for (bool hbr : {false, true}) {
      const double fs = hbr ? 450.0 : 25.0, window = (hbr ? 4096.0 : 1024.0) / fs,
                   offset = hbr ? 360.0 : 0.0;
      const double fPass = staff::calibration::CalibrationParams::staff(
                               hbr ? staff::core::BitRate::kHbr : staff::core::BitRate::kNbr)
                               .leastSquares.passBandStartHz;
      std::vector<std::size_t> rows;  // calibrated rows of this segment, in order
      for (std::size_t i = 0; i < cal.rows.size(); ++i) {
        const auto it = byTime.find(cal.time[i]);
        if (it != byTime.end() && truth.at(it->second, "rate") == (hbr ? 1.0 : 0.0))
          rows.push_back(i);
      }
      ASSERT_GT(rows.size(), 1000u);
      // References per axis: 0 brick wall, 1 the staff band edge, 2 the wave-only truth.
      std::array<std::array<std::vector<double>, 3>, 3> ref;
      for (int a = 0; a < 3; ++a) {
        std::vector<double> x;
        for (std::size_t i : rows) {
          x.push_back(truth.at(byTime[cal.time[i]], std::string(axes[a]) + "_sr2_nt"));
          ref[2][a].push_back(truth.at(byTime[cal.time[i]], std::string(axes[a]) + "_sr2_nodc_nt"));
        }
        ref[0][a] = bandPassed(x, fs, 0.1, fs / 2);  // the presets' f_cut and f_max
        ref[1][a] = bandPassed(x, fs, 0.1, fs / 2, fPass);
      }
      const std::int64_t t0 = truth.time.front();
      struct Stats {
        std::array<double, 3> rms{},
            cleanRms{};  // per reference; clean: without SPIN_TONE_CHANGING
        double worst = 0.0, cleanWorstWave = 0.0, flagged = 0.0;
        std::size_t samples = 0;
      };
      auto stats = [&](double from, double to) {
        Stats st;
        std::array<double, 3> sum{}, clean{};
        std::size_t n = 0, f = 0;
        for (std::size_t r = 0; r < rows.size(); ++r) {
          const std::size_t i = rows[r];
          const double t = static_cast<double>(cal.time[i] - t0) * 1e-9;
          const auto q = static_cast<staff::core::QualityFlags>(cal.at(i, "quality"));
          if (t < from || t > to || (q & kUnusable)) continue;
          const bool changing = (q & staff::core::kSpinToneChanging) != 0;
          for (int k = 0; k < 3; ++k) {
            double e2 = 0.0;
            for (int a = 0; a < 3; ++a) {
              const double d = cal.at(i, std::string(axes[a]) + "_nt") - ref[k][a][r];
              e2 += d * d;
            }
            sum[k] += e2;
            if (!changing) clean[k] += e2;
            if (k == 0) st.worst = std::max(st.worst, std::sqrt(e2));
            if (k == 2 && !changing) st.cleanWorstWave = std::max(st.cleanWorstWave, std::sqrt(e2));
          }
          f += changing ? 1 : 0;
          ++n;
        }
        for (int k = 0; k < 3; ++k) {
          st.rms[k] = std::sqrt(sum[k] / static_cast<double>(std::max<std::size_t>(n, 1)));
          st.cleanRms[k] =
              std::sqrt(clean[k] / static_cast<double>(std::max<std::size_t>(n - f, 1)));
        }
        st.flagged = static_cast<double>(f) / static_cast<double>(std::max<std::size_t>(n, 1));
        st.samples = n;
        return st;
      };
      // Quiet: a window away from the changes and the segment's ends. None with the staff NBR fit
      // span: its EDGE reaches 60.4 s into the segment, its weight 60.5 s before the first change.
      const Stats quiet = stats(offset + 30.0, offset + 80.0 - window);
      if (quiet.samples == 0)
        std::printf("%s %s quiet : no usable samples before the first change\n", preset.c_str(),
                    hbr ? "HBR" : "NBR");
      else
        std::printf(
            "%s %s quiet : error rms %.4f nT (brick-wall reference), %.4f nT (staff band edge), "
            "%.4f "
            "nT "
            "(wave-only); flagged %.4f\n",
            preset.c_str(), hbr ? "HBR" : "NBR", quiet.rms[0], quiet.rms[1], quiet.rms[2],
            quiet.flagged);
      EXPECT_EQ(quiet.flagged, 0.0) << preset;
      for (const Change& c : changes) {
        const Stats st = stats(offset + c.atS - window / 2, offset + c.atS + 40.0 + window / 2);
        std::printf(
            "%s %s %-6s: error rms %.3f nT (max %.3f) brick-wall reference, %.3f nT staff band "
            "edge, %.3f nT "
            "wave-only; %.0f%% flagged SPIN_TONE_CHANGING; the others: %.3f / %.3f / %.3f nT (max "
            "%.3f "
            "wave-only)\n",
            preset.c_str(), hbr ? "HBR" : "NBR", c.shape, st.rms[0], st.worst, st.rms[1], st.rms[2],
            100 * st.flagged, st.cleanRms[0], st.cleanRms[1], st.cleanRms[2], st.cleanWorstWave);
        rmsDuring[preset][std::string(hbr ? "HBR " : "NBR ") + c.shape] = st.rms[0];
        // What staff leaves unflagged during a change: within 0.1 % of the change (1 nT rms) of the
        // reference through its own band edge.
        if (preset == "staff") {
          EXPECT_LT(st.cleanRms[1], 1.0) << (hbr ? "HBR " : "NBR ") << c.shape;
        }
      }
    }
  }
  for (const auto& [what, caaRms] : rmsDuring["caa"])
    EXPECT_LT(rmsDuring["staff"][what], caaRms) << what;
}

}  // namespace
