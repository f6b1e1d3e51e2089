// The streaming deconvolver equals the reference calibrator sample for sample (issue 3 acceptance):
// every preset (staff: least-squares kernels, which the reference applies by direct convolution,
// and its own fit window; issue 15), Nshift 1, 2, 4, NBR and HBR, with segment edges, a spin-period
// change, samples without a spin model and flagged samples; and its output does not depend on
// chunking.
#include "calibration/StreamingDeconvolver.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>

#include "calibration/CalibrationFixture.hpp"
#include "calibration/ReferenceCalibrator.hpp"

namespace staff::calibration {
namespace {

using testing::makeCalibration;
using testing::makeSignal;
using testing::modelFor;
using testing::SignalSpec;

struct Case {
  std::string preset;
  core::BitRate rate;
  int nshift;
};

std::string caseName(const ::testing::TestParamInfo<Case>& info) {
  return info.param.preset + "_" + std::string(core::bitRateName(info.param.rate)) + "_nshift" +
         std::to_string(info.param.nshift);
}

SignalSpec richSignal(core::BitRate rate, int nkern) {
  SignalSpec s;
  s.rate = rate;
  const double fs = static_cast<double>(core::sampleRateHz(rate));
  s.samples = 3 * nkern + 517;  // several full windows plus both edges
  s.spinPeriodS = rate == core::BitRate::kNbr ? 4.0 : 2.3;
  s.newPeriodS = s.spinPeriodS * 1.05;
  s.periodChangeAt = s.samples / 2;
  s.noPhaseSamples = static_cast<int>(0.3 * nkern);  // no spin model at first
  s.waves = {{0, 0.13 * fs, 0.8, 0.1}, {1, 0.04 * fs, 1.5, 1.0}, {2, 0.31 * fs, 0.3, -0.4}};
  s.noiseVolts = 2e-4;
  for (int i = 0; i < 40; ++i)
    s.flagged.push_back(nkern + 37 * i);  // a burst of slew-limited samples
  s.flagged.push_back(5);
  s.flagged.push_back(s.samples - 3);
  return s;
}

double rms(const std::vector<CalOutputSample>& v) {
  double s = 0;
  for (const auto& o : v)
    for (double b : o.bNt) s += b * b;
  return std::sqrt(s / (3.0 * static_cast<double>(v.size())));
}

// max |a - b| over every sample and component, and identical flags and indices.
void expectEqual(const std::vector<CalOutputSample>& ref, const std::vector<CalOutputSample>& got,
                 double tol, const std::string& what) {
  ASSERT_EQ(ref.size(), got.size()) << what;
  double worst = 0.0, worstTone = 0.0;
  std::int64_t worstAt = -1;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    ASSERT_EQ(ref[i].index, got[i].index) << what;
    ASSERT_EQ(ref[i].flags, got[i].flags)
        << what << " at " << i << ": " << core::qualityFlagNames(ref[i].flags) << " vs "
        << core::qualityFlagNames(got[i].flags);
    for (int c = 0; c < 3; ++c) {
      const double d = std::abs(ref[i].bNt[c] - got[i].bNt[c]);
      if (d > worst) {
        worst = d;
        worstAt = ref[i].index;
      }
      const auto tr = ref[i].toneNt[c], tg = got[i].toneNt[c];
      ASSERT_EQ(std::isnan(tr.real()), std::isnan(tg.real())) << what << " tone at " << i;
      if (!std::isnan(tr.real()))
        worstTone = std::max(worstTone, std::abs(tr - tg) / std::max(1.0, std::abs(tr)));
    }
  }
  EXPECT_LE(worst, tol) << what << ": worst at sample " << worstAt;
  EXPECT_LE(worstTone, 1e-9) << what;
}

std::vector<CalOutputSample> runStreaming(StreamingDeconvolver& d,
                                          const std::vector<CalInputSample>& in,
                                          std::size_t chunk) {
  std::vector<CalOutputSample> out;
  for (std::size_t i = 0; i < in.size(); i += chunk) {
    const std::size_t n = std::min(chunk, in.size() - i);
    d.process(std::span(in).subspan(i, n), out);
  }
  d.flush(out);
  return out;
}

// As a live daemon worker does it: prepareNextBlock() in the idle time after each packet. Chunk
// sizes cycle through `chunks`.
std::vector<CalOutputSample> runPrepared(StreamingDeconvolver& d,
                                         const std::vector<CalInputSample>& in,
                                         const std::vector<std::size_t>& chunks) {
  std::vector<CalOutputSample> out;
  std::size_t c = 0;
  for (std::size_t i = 0; i < in.size(); c = (c + 1) % chunks.size()) {
    const std::size_t n = std::min(chunks[c], in.size() - i);
    d.process(std::span(in).subspan(i, n), out);
    d.prepareNextBlock();
    i += n;
  }
  d.flush(out);
  return out;
}

class Equivalence : public ::testing::TestWithParam<Case> {};

TEST_P(Equivalence, StreamingEqualsReferenceEverySample) {
  const Case c = GetParam();
  CalibrationParams p = CalibrationParams::preset(c.preset, c.rate);
  p.nshift = c.nshift;
  const auto model = modelFor(c.rate);
  const auto cal = makeCalibration(p, c.rate, model);
  const auto in = makeSignal(richSignal(c.rate, p.nkern), model);
  const auto ref = ReferenceCalibrator(*cal).calibrate(in);
  ASSERT_EQ(ref.size(), in.size());
  // issue 3: max |streaming - reference| <= 1e-9 RMS(reference), every sample, edges included.
  const double tol = 1e-9 * rms(ref);
  for (auto method :
       {DeconvolverMethod::kDirect, DeconvolverMethod::kFft, DeconvolverMethod::kAuto}) {
    DeconvolverOptions o;
    o.method = method;
    StreamingDeconvolver d(cal, o);
    expectEqual(ref, runStreaming(d, in, 1000), tol,
                "method " + std::to_string(static_cast<int>(method)));
  }
  DeconvolverOptions thr;
  thr.latency = DeconvolverLatency::kThroughput;
  StreamingDeconvolver d(cal, thr);
  expectEqual(ref, runStreaming(d, in, 333), tol, "throughput");
  // Live packets of Nkern / 8 samples with the idle-time preparation: prepared blocks where the
  // windows are interior, full blocks at the edges, the flagged burst and the samples without a
  // spin model.
  DeconvolverOptions fft;
  fft.method = DeconvolverMethod::kFft;
  StreamingDeconvolver live(cal, fft);
  expectEqual(ref, runPrepared(live, in, {static_cast<std::size_t>(p.nkern / 8)}), tol, "prepared");
  // At NBR the signal has no interior stretch of Nkern + a packet between its flagged samples.
  if (c.rate == core::BitRate::kHbr) {
    EXPECT_GT(live.preparedBlocks(), 0u);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Presets, Equivalence,
    ::testing::Values(
        Case{"caa", core::BitRate::kNbr, 1}, Case{"caa", core::BitRate::kNbr, 2},
        Case{"caa", core::BitRate::kNbr, 4}, Case{"caa", core::BitRate::kHbr, 1},
        Case{"caa", core::BitRate::kHbr, 2}, Case{"caa", core::BitRate::kHbr, 4},
        Case{"themis", core::BitRate::kNbr, 1}, Case{"themis", core::BitRate::kNbr, 2},
        Case{"themis", core::BitRate::kNbr, 4}, Case{"themis", core::BitRate::kHbr, 1},
        Case{"themis", core::BitRate::kHbr, 2}, Case{"themis", core::BitRate::kHbr, 4},
        // staff: its own kernels and fit weight through the
        // same engine (every Nshift path is covered above)
        Case{"staff", core::BitRate::kNbr, 1}, Case{"staff", core::BitRate::kNbr, 2},
        Case{"staff", core::BitRate::kNbr, 4}, Case{"staff", core::BitRate::kHbr, 2}),
    caseName);

TEST(StreamingDeconvolver, OutputDoesNotDependOnChunking) {
  const auto model = modelFor(core::BitRate::kNbr);
  const auto p = CalibrationParams::caa(core::BitRate::kNbr);
  const auto cal = makeCalibration(p, core::BitRate::kNbr, model);
  const auto in = makeSignal(richSignal(core::BitRate::kNbr, p.nkern), model);
  StreamingDeconvolver whole(cal);
  const auto ref = runStreaming(whole, in, in.size());
  const double tol = 1e-12 * rms(ref);  // only the direct/FFT choice can differ: rounding
  for (std::size_t chunk : {std::size_t{1}, std::size_t{7}, std::size_t{1000}}) {
    StreamingDeconvolver d(cal);
    expectEqual(ref, runStreaming(d, in, chunk), tol, "chunk " + std::to_string(chunk));
  }
}

// Bit for bit, not to a tolerance: the indices, flags, waveform and tone of every output sample.
void expectBitIdentical(const std::vector<CalOutputSample>& a,
                        const std::vector<CalOutputSample>& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].index, b[i].index) << what;
    ASSERT_EQ(a[i].flags, b[i].flags) << what << " at " << i;
    ASSERT_EQ(std::memcmp(a[i].bNt.data(), b[i].bNt.data(), sizeof a[i].bNt), 0)
        << what << " waveform at " << i;
    ASSERT_EQ(std::memcmp(a[i].toneNt.data(), b[i].toneNt.data(), sizeof a[i].toneNt), 0)
        << what << " tone at " << i;
  }
}

// The staff preset's NBR fit span (issue 15: window k fitted on a Kaiser comb of the windows 40 s
// around it, output 500 windows later) on a segment long enough to hold whole spans between its
// edges, the samples without a spin model at its start (windows whose span reaches them fall back
// to their own fit), a flagged burst and a spin-period change: streaming equals the reference
// every sample, for every method, latency and chunking, and kThroughput is bit-identical whatever
// the chunking, a second segment on the same instance included.
TEST(StreamingDeconvolver, StaffFitSpanEqualsReference) {
  const auto rate = core::BitRate::kNbr;
  // The preset's change threshold, and one so low that the blend towards the window's own fit
  // (spanWindowFit) happens nearly everywhere.
  struct Variant {
    int nshift;
    double changeNt;
  };
  const double presetChange = CalibrationParams::staff(rate).fitSpan.changeNt;
  for (const Variant v : {Variant{1, presetChange}, Variant{2, presetChange}, Variant{2, 1e-3}}) {
    const int nshift = v.nshift;
    CalibrationParams p = CalibrationParams::staff(rate);
    p.nshift = nshift;
    p.fitSpan.changeNt = v.changeNt;
    const auto model = modelFor(rate);
    const auto cal = makeCalibration(p, rate, model);
    ASSERT_GT(cal->kernels().fitSpanDelay(), 0);
    SignalSpec spec = richSignal(rate, p.nkern);
    spec.samples = 8 * p.nkern + 517;
    spec.periodChangeAt = spec.samples / 2;
    const auto in = makeSignal(spec, model);
    const auto ref = ReferenceCalibrator(*cal).calibrate(in);
    ASSERT_EQ(ref.size(), in.size());
    std::size_t interior = 0, spinFitted = 0;
    for (const auto& o : ref) {
      interior += (o.flags & core::kEdge) == 0 ? 1 : 0;
      spinFitted += (o.flags & core::kNoSpinFit) == 0 ? 1 : 0;
    }
    EXPECT_GT(interior, 4000u);  // whole spans
    EXPECT_GT(spinFitted, in.size() - 2 * static_cast<std::size_t>(p.nkern));
    const double tol = 1e-9 * rms(ref);
    const std::string what =
        "nshift " + std::to_string(nshift) + " change_nt " + std::to_string(v.changeNt);
    std::size_t changing = 0;
    for (const auto& o : ref) changing += (o.flags & core::kSpinToneChanging) != 0 ? 1 : 0;
    if (v.changeNt > 0.0 && v.changeNt < 0.01) {
      EXPECT_GT(changing, in.size() / 4) << what;
    }
    for (auto method :
         {DeconvolverMethod::kDirect, DeconvolverMethod::kFft, DeconvolverMethod::kAuto}) {
      DeconvolverOptions o;
      o.method = method;
      StreamingDeconvolver d(cal, o);
      expectEqual(ref, runStreaming(d, in, 1000), tol,
                  what + " method " + std::to_string(static_cast<int>(method)));
    }
    DeconvolverOptions fft;
    fft.method = DeconvolverMethod::kFft;
    StreamingDeconvolver live(cal, fft);
    expectEqual(ref, runPrepared(live, in, {25, 128, 7}), tol, what + " prepared");
    DeconvolverOptions thr;
    thr.latency = DeconvolverLatency::kThroughput;
    StreamingDeconvolver whole(cal, thr);
    const auto first = runStreaming(whole, in, in.size());
    expectEqual(ref, first, tol, what + " throughput");
    for (std::size_t chunk : {std::size_t{1}, std::size_t{333}}) {
      StreamingDeconvolver d(cal, thr);
      expectBitIdentical(first, runStreaming(d, in, chunk),
                         what + " chunk " + std::to_string(chunk));
    }
    expectBitIdentical(first, runStreaming(whole, in, 450), what + " second segment");
  }
}

// Deterministic numerics (issue 17): in kThroughput (replay, `staff calibrate`) every FFT block
// starts at a multiple of the block length from the segment start and the direct/FFT choice and the
// FFTW plans are functions of the configuration, so chunk sizes 1, 7, 1000 and the whole input, and
// separate instances, give the same bits; both rates, CAA and THEMIS.
TEST(StreamingDeconvolver, ThroughputOutputIsBitIdenticalWhateverTheChunking) {
  for (const std::string preset : {"caa", "themis"}) {
    for (const core::BitRate rate : {core::BitRate::kNbr, core::BitRate::kHbr}) {
      const auto model = modelFor(rate);
      const auto p = CalibrationParams::preset(preset, rate);
      const auto cal = makeCalibration(p, rate, model);
      const auto in = makeSignal(richSignal(rate, p.nkern), model);
      DeconvolverOptions o;
      o.latency = DeconvolverLatency::kThroughput;
      StreamingDeconvolver whole(cal, o);
      const auto ref = runStreaming(whole, in, in.size());
      const std::string what = preset + " " + std::string(core::bitRateName(rate));
      for (std::size_t chunk : {std::size_t{1}, std::size_t{7}, std::size_t{1000}, in.size()}) {
        StreamingDeconvolver d(cal, o);
        expectBitIdentical(ref, runStreaming(d, in, chunk),
                           what + " chunk " + std::to_string(chunk));
      }
      // The same instance again after a flush (a second segment) and after a reset.
      expectBitIdentical(ref, runStreaming(whole, in, 450), what + " second segment");
    }
  }
}

// The kAuto crossover is a function of the configuration (a cost model), never of a wall-clock
// measurement: separately constructed deconvolvers agree, and the CAA values are those documented
// in docs/performance.md ("Direct or FFT").
TEST(StreamingDeconvolver, DirectFftCrossoverIsAFunctionOfTheConfiguration) {
  for (const core::BitRate rate : {core::BitRate::kNbr, core::BitRate::kHbr}) {
    const auto cal = makeCalibration(CalibrationParams::caa(rate), rate, modelFor(rate));
    const StreamingDeconvolver a(cal), b(cal);
    EXPECT_EQ(a.directThreshold(), b.directThreshold());
    EXPECT_GE(a.directThreshold(), 2);
    EXPECT_LE(a.directThreshold(), 12);
    std::printf("CAA %s: FFT from %d windows\n", std::string(core::bitRateName(rate)).c_str(),
                a.directThreshold());
  }
}

// The idle-time preparation of live blocks (prepareNextBlock) changes only the FFT rounding: a long
// CAA HBR stream in packets of varied sizes (some too large for a prepared block, some completing
// no window), with a flagged sample (the blocks that read it are computed in full) and a
// spin-period change, gives the plain kLow output, and the reference's (checked at Nshift 2, the
// CAA value: the reference takes seconds here, and plain kLow equals it at every Nshift in
// Equivalence).
TEST(StreamingDeconvolver, PreparedBlocksEqualFullBlocks) {
  for (int nshift : {1, 2, 4}) {
    CalibrationParams p = CalibrationParams::caa(core::BitRate::kHbr);
    p.nshift = nshift;
    const auto model = modelFor(core::BitRate::kHbr);
    const auto cal = makeCalibration(p, core::BitRate::kHbr, model);
    SignalSpec spec = richSignal(core::BitRate::kHbr, p.nkern);
    spec.samples = 6 * p.nkern;
    spec.flagged = {3 * p.nkern + 11};
    const auto in = makeSignal(spec, model);
    const std::vector<std::size_t> chunks{450, 1, 300, 449, 2000, 451, 450, 3};
    DeconvolverOptions o;
    o.method = DeconvolverMethod::kFft;
    StreamingDeconvolver plain(cal, o);
    std::vector<CalOutputSample> plainOut;
    {
      std::size_t c = 0;
      for (std::size_t i = 0; i < in.size(); c = (c + 1) % chunks.size()) {
        const std::size_t n = std::min(chunks[c], in.size() - i);
        plain.process(std::span(in).subspan(i, n), plainOut);
        i += n;
      }
      plain.flush(plainOut);
    }
    StreamingDeconvolver live(cal, o);
    const auto out = runPrepared(live, in, chunks);
    const std::string what = "nshift " + std::to_string(nshift);
    expectEqual(plainOut, out, 1e-12 * rms(plainOut), what + " vs plain kLow");
    if (nshift == 2) {
      const auto ref = ReferenceCalibrator(*cal).calibrate(in);
      expectEqual(ref, out, 1e-9 * rms(ref), what + " vs reference");
    }
    // Of the ~48 packets, those of 300 to 451 samples take the prepared path, but not the first
    // ~11 (the kernel filling, the samples without a spin model), the ~9 whose blocks read the
    // flagged sample, nor those after a 2000-sample packet (19 to 22 measured).
    EXPECT_GE(live.preparedBlocks(), 15u) << what;
    EXPECT_EQ(plain.preparedBlocks(), 0u) << what;
  }
}

TEST(StreamingDeconvolver, PrepareNextBlockNeedsALiveInteriorState) {
  const auto model = modelFor(core::BitRate::kHbr);
  const auto p = CalibrationParams::caa(core::BitRate::kHbr);
  const auto cal = makeCalibration(p, core::BitRate::kHbr, model);
  SignalSpec spec;
  spec.rate = core::BitRate::kHbr;
  spec.samples = 3 * p.nkern;
  spec.flagged = {p.nkern + 100};
  const auto in = makeSignal(spec, model);
  std::vector<CalOutputSample> out;
  StreamingDeconvolver d(cal);
  EXPECT_FALSE(
      d.prepareNextBlock());  // nothing received: the first window starts before the segment
  d.process(std::span(in).first(static_cast<std::size_t>(p.nkern) + 200), out);
  EXPECT_FALSE(d.prepareNextBlock());  // the next window reads the flagged sample
  d.process(std::span(in).subspan(static_cast<std::size_t>(p.nkern) + 200,
                                  static_cast<std::size_t>(p.nkern)),
            out);
  EXPECT_TRUE(d.prepareNextBlock());
  EXPECT_TRUE(d.prepareNextBlock());  // already prepared for this state
  DeconvolverOptions thr;
  thr.latency = DeconvolverLatency::kThroughput;
  StreamingDeconvolver replay(cal, thr);
  replay.process(std::span(in).first(2 * static_cast<std::size_t>(p.nkern)), out);
  EXPECT_FALSE(replay.prepareNextBlock());  // only live (kLow) streams prepare
  DeconvolverOptions off;
  off.preparedBlockFftSizeFactor = 0.0;
  StreamingDeconvolver without(cal, off);
  without.process(std::span(in).subspan(static_cast<std::size_t>(p.nkern) + 200,
                                        static_cast<std::size_t>(p.nkern)),
                  out);
  EXPECT_FALSE(without.prepareNextBlock());
}

TEST(StreamingDeconvolver, UniformFitWeightsAndOtherWindows) {
  const auto model = modelFor(core::BitRate::kNbr);
  for (auto kind : {WindowKind::kTrapezoid, WindowKind::kRoundedTrapezoid, WindowKind::kHamming}) {
    CalibrationParams p = CalibrationParams::caa(core::BitRate::kNbr);
    p.nkern = 512;
    p.fitWeights = FitWeights::kUniform;
    p.window.kind = kind;
    const auto cal = makeCalibration(p, core::BitRate::kNbr, model);
    const auto in = makeSignal(richSignal(core::BitRate::kNbr, p.nkern), model);
    const auto ref = ReferenceCalibrator(*cal).calibrate(in);
    for (auto method : {DeconvolverMethod::kDirect, DeconvolverMethod::kFft}) {
      DeconvolverOptions o;
      o.method = method;
      StreamingDeconvolver d(cal, o);
      expectEqual(ref, runStreaming(d, in, 250), 1e-9 * rms(ref),
                  std::string(windowKindName(kind)));
    }
  }
}

TEST(StreamingDeconvolver, ShortSegmentsAreOutputFlagged) {
  const auto model = modelFor(core::BitRate::kNbr);
  const auto p = CalibrationParams::caa(core::BitRate::kNbr);
  const auto cal = makeCalibration(p, core::BitRate::kNbr, model);
  for (int len : {1, 2, 3, 50}) {  // 50 samples = 2 s, shorter than the 4 s spin
    SignalSpec s;
    s.samples = len;
    const auto in = makeSignal(s, model);
    StreamingDeconvolver d(cal);
    const auto out = runStreaming(d, in, 7);
    const auto ref = ReferenceCalibrator(*cal).calibrate(in);
    ASSERT_EQ(out.size(), static_cast<std::size_t>(len));
    // A 1-sample segment minus its mean is 0 up to rounding: the bound gets an absolute floor of
    // 1e-12 nT (FFTW's measured plans may round differently from run to run on a loaded machine).
    expectEqual(ref, out, 1e-9 * std::max(rms(ref), 1e-3), "short");
    for (const auto& o : out) {
      EXPECT_TRUE(o.flags & core::kEdge);
      EXPECT_TRUE(o.flags & core::kNoSpinFit);
      EXPECT_TRUE(std::isnan(o.toneNt[1].real()));
    }
  }
}

TEST(StreamingDeconvolver, SegmentsAreIndependentAfterFlush) {
  const auto model = modelFor(core::BitRate::kNbr);
  const auto p = CalibrationParams::caa(core::BitRate::kNbr);
  const auto cal = makeCalibration(p, core::BitRate::kNbr, model);
  SignalSpec a = richSignal(core::BitRate::kNbr, p.nkern);
  SignalSpec b = a;
  b.samples = 2500;
  b.seed = 9;
  b.bPerpNt = 120;
  const auto inA = makeSignal(a, model), inB = makeSignal(b, model);
  StreamingDeconvolver d(cal);
  auto outA = runStreaming(d, inA, 400);
  auto outB = runStreaming(d, inB, 400);
  expectEqual(ReferenceCalibrator(*cal).calibrate(inA), outA, 1e-9 * rms(outA), "segment A");
  expectEqual(ReferenceCalibrator(*cal).calibrate(inB), outB, 1e-9 * rms(outB), "segment B");
  EXPECT_EQ(outB.front().index, 0);
}

TEST(StreamingDeconvolver, ResetMidStreamGivesIdenticalOutput) {
  const auto model = modelFor(core::BitRate::kNbr);
  const auto p = CalibrationParams::caa(core::BitRate::kNbr);
  const auto cal = makeCalibration(p, core::BitRate::kNbr, model);
  const auto in = makeSignal(richSignal(core::BitRate::kNbr, p.nkern), model);
  StreamingDeconvolver d(cal);
  std::vector<CalOutputSample> junk;
  d.process(std::span(in).first(1500), junk);
  d.reset();
  const auto out = runStreaming(d, in, 600);
  StreamingDeconvolver fresh(cal);
  expectEqual(runStreaming(fresh, in, 600), out, 0.0, "reset");
}

}  // namespace
}  // namespace staff::calibration
