// Deconvolver options are checked by validate() with a ConfigError naming the field (issue 17: they
// were aborting asserts), and the one output channel hands full chunks on without changing a bit.
#include "calibration/DeconvolverOptions.hpp"

#include <gtest/gtest.h>

#include <cstring>

#include "calibration/CalibrationFixture.hpp"
#include "calibration/StreamingDeconvolver.hpp"
#include "core/Error.hpp"

namespace staff::calibration {
namespace {

std::string fieldOf(const DeconvolverOptions& o) {
  try {
    o.validate();
  } catch (const core::ConfigError& e) {
    EXPECT_FALSE(e.fix().empty());
    return e.field();
  }
  return "";
}

TEST(DeconvolverOptions, ValidateNamesTheBadField) {
  EXPECT_EQ(fieldOf(DeconvolverOptions{}), "");
  DeconvolverOptions o;
  o.fftSizeFactor = 1;
  EXPECT_EQ(fieldOf(o), "deconvolver.fft_size_factor");
  o.fftSizeFactor = 17;
  EXPECT_EQ(fieldOf(o), "deconvolver.fft_size_factor");
  o = {};
  o.smallBlockFftSizeFactor = 1.0;
  EXPECT_EQ(fieldOf(o), "deconvolver.small_block_fft_size_factor");
  o.smallBlockFftSizeFactor = 0.0;
  EXPECT_EQ(fieldOf(o), "");
  o = {};
  o.preparedBlockFftSizeFactor = 1.5;
  EXPECT_EQ(fieldOf(o), "deconvolver.prepared_block_fft_size_factor");
  o.preparedBlockFftSizeFactor = -0.1;
  EXPECT_EQ(fieldOf(o), "deconvolver.prepared_block_fft_size_factor");
  o = {};
  o.directThreshold = -1;
  EXPECT_EQ(fieldOf(o), "deconvolver.direct_threshold");
  // kDirect builds no FFT engine: its factors are not used, so not checked.
  o = {};
  o.method = DeconvolverMethod::kDirect;
  o.fftSizeFactor = 0;
  EXPECT_EQ(fieldOf(o), "");
}

TEST(DeconvolverOptions, TheDeconvolverRejectsBadOptionsWithAConfigError) {
  const auto rate = core::BitRate::kNbr;
  const auto cal =
      testing::makeCalibration(CalibrationParams::caa(rate), rate, testing::modelFor(rate));
  DeconvolverOptions o;
  o.fftSizeFactor = 32;
  EXPECT_THROW(StreamingDeconvolver(cal, o), core::ConfigError);
}

TEST(DeconvolverOutput, HandsOnFullChunksBitIdentically) {
  const auto rate = core::BitRate::kHbr;
  const auto p = CalibrationParams::caa(rate);
  const auto model = testing::modelFor(rate);
  const auto cal = testing::makeCalibration(p, rate, model);
  testing::SignalSpec s;
  s.rate = rate;
  s.samples = 5 * p.nkern;
  s.noiseVolts = 1e-3;
  const auto in = testing::makeSignal(s, model);
  DeconvolverOptions o;
  o.latency = DeconvolverLatency::kThroughput;
  StreamingDeconvolver whole(cal, o), chunked(cal, o);
  std::vector<CalOutputSample> ref, got, rest;
  std::size_t producedRef = 0, producedGot = 0, handOns = 0;
  constexpr std::size_t kChunk = 1000;
  const auto handOn = [&](std::vector<CalOutputSample>& v) {
    EXPECT_GE(v.size(), kChunk);
    EXPECT_LT(v.size(),
              kChunk + static_cast<std::size_t>(p.nshift));  // one window past the chunk at most
    got.insert(got.end(), v.begin(), v.end());
    v.clear();
    ++handOns;
  };
  for (std::size_t i = 0; i < in.size(); i += 3000) {
    const auto part = std::span(in).subspan(i, std::min<std::size_t>(3000, in.size() - i));
    producedRef += whole.process(part, ref).produced;
    producedGot += chunked.process(part, DeconvolverOutput(rest, kChunk, handOn)).produced;
    got.insert(got.end(), rest.begin(), rest.end());  // what was left at the end of the call
    rest.clear();
  }
  producedRef += whole.flush(ref).produced;
  producedGot += chunked.flush(DeconvolverOutput(rest, kChunk, handOn)).produced;
  got.insert(got.end(), rest.begin(), rest.end());
  EXPECT_GE(handOns, ref.size() / kChunk - 5);  // full blocks are handed on in pieces
  EXPECT_EQ(producedRef, ref.size());
  EXPECT_EQ(producedGot, got.size());
  ASSERT_EQ(ref.size(), got.size());
  for (std::size_t i = 0; i < ref.size(); ++i) {
    ASSERT_EQ(ref[i].index, got[i].index);
    ASSERT_EQ(ref[i].flags, got[i].flags);
    ASSERT_EQ(std::memcmp(ref[i].bNt.data(), got[i].bNt.data(), sizeof ref[i].bNt), 0) << i;
  }
}

}  // namespace
}  // namespace staff::calibration
