// Tests of ProductSink: frame selection, the keep window, chunk independence, CSV time columns and
// metadata comments, the DC cadence and spectra reaching the backend.
#include "products/ProductSink.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "frames/FrameChain.hpp"

namespace staff::products {
namespace {

// 450 Hz samples from a TT2000 start, one segment, values a function of the index.
pipeline::PipelineOutput samples(core::Tt2000Ns t0, int n, std::uint64_t firstIndex = 0) {
  pipeline::PipelineOutput po;
  const core::SampleClock clock(t0, 450);
  for (int k = 0; k < n; ++k) {
    pipeline::CalibratedSample s;
    s.sampleIndex = firstIndex + static_cast<std::uint64_t>(k);
    s.time = clock.timeNs(k);
    s.rate = core::BitRate::kHbr;
    s.segment = 1;
    const double x = 0.001 * k;
    s.bDss = core::Vec3<core::frame::Dss>(x, 2 * x, 3 * x);
    s.bSr2 = core::Vec3<core::frame::Sr2>(std::sin(x), std::cos(x), -x);
    s.dcSr2 = core::Vec3<core::frame::Sr2>(10.0, -5.0, 0.0);
    s.bGse = core::Vec3<core::frame::Gse>(-x, x, 0.5);
    s.dcGse = core::Vec3<core::frame::Gse>(1.0, 2.0, 3.0);
    s.thetaRad = 0.01;
    s.spinPeriodS = 4.0;
    s.flags = k % 5 == 0 ? core::QualityFlags{core::kEdge} : core::QualityFlags{0};
    po.samples.push_back(s);
  }
  return po;
}

// Collects what reaches the backend.
struct Recorder final : ProductBackend {
  SampleColumns s;
  DcColumns d;
  std::size_t spectrumCount = 0;
  std::vector<std::size_t> sampleChunks;
  bool finished = false;
  void samples(const SampleColumns& c) override {
    sampleChunks.push_back(c.size());
    s.tt2000.insert(s.tt2000.end(), c.tt2000.begin(), c.tt2000.end());
    s.unixNs.insert(s.unixNs.end(), c.unixNs.begin(), c.unixNs.end());
    s.b.insert(s.b.end(), c.b.begin(), c.b.end());
    s.quality.insert(s.quality.end(), c.quality.begin(), c.quality.end());
  }
  void dc(const DcColumns& c) override {
    d.tt2000.insert(d.tt2000.end(), c.tt2000.begin(), c.tt2000.end());
  }
  void spectra(const SpectrumColumns& c) override { spectrumCount += c.size(); }
  void finish(const RunSummary&) override { finished = true; }
};

const core::Tt2000Ns kT0 = *core::parseUtcIso("2016-12-31T23:59:58Z");

TEST(ProductSink, FramesAndDcAddedBack) {
  const auto po = samples(kT0, 10);
  for (auto frame : {OutFrame::kDss, OutFrame::kSr2, OutFrame::kIsr2, OutFrame::kGse}) {
    for (bool dc : {false, true}) {
      ProductOptions o;
      o.frame = frame;
      o.withDc = dc;
      Recorder r;
      ProductSink sink(o, r);
      sink.add(po);
      sink.finish();
      ASSERT_EQ(r.s.tt2000.size(), 10u);
      const auto& s = po.samples[3];
      Eigen::Vector3d want;
      switch (frame) {
        case OutFrame::kDss:
          want = s.bDss.v;
          break;
        case OutFrame::kSr2:
          want = s.bSr2.v + (dc ? s.dcSr2.v : Eigen::Vector3d::Zero());
          break;
        case OutFrame::kIsr2:
          want = frames::FrameChain::sr2ToIsr2().matrix() *
                 (s.bSr2.v + (dc ? s.dcSr2.v : Eigen::Vector3d::Zero()));
          break;
        case OutFrame::kGse:
          want = s.bGse.v + (dc ? s.dcGse.v : Eigen::Vector3d::Zero());
          break;
      }
      EXPECT_EQ(r.s.b[9], want.x());
      EXPECT_EQ(r.s.b[10], want.y());
      EXPECT_EQ(r.s.b[11], want.z());
      EXPECT_TRUE(r.finished);
    }
  }
}

TEST(ProductSink, OutputIndependentOfChunkSizeAndOfHowTheInputIsCut) {
  const auto whole = samples(kT0, 2000);
  Recorder ref;
  {
    ProductOptions o;
    o.chunkRecords = 100000;
    ProductSink sink(o, ref);
    sink.add(whole);
    sink.finish();
  }
  for (std::size_t chunk : {1u, 7u, 450u}) {
    ProductOptions o;
    o.chunkRecords = chunk;
    Recorder r;
    ProductSink sink(o, r);
    for (std::size_t i = 0; i < whole.samples.size(); i += 333) {
      pipeline::PipelineOutput part;
      part.samples.assign(
          whole.samples.begin() + static_cast<long>(i),
          whole.samples.begin() + static_cast<long>(std::min(i + 333, whole.samples.size())));
      sink.add(part);
    }
    sink.finish();
    EXPECT_EQ(r.s.tt2000, ref.s.tt2000);
    EXPECT_EQ(r.s.b, ref.s.b);
    EXPECT_EQ(r.s.quality, ref.s.quality);
    EXPECT_EQ(r.d.tt2000, ref.d.tt2000);
    for (std::size_t n : r.sampleChunks) EXPECT_LE(n, chunk);
  }
}

TEST(ProductSink, KeepWindowIsHalfOpenForSamplesAndDcValues) {
  const auto po = samples(kT0, 4 * 450);  // 4 s
  ProductOptions o;
  o.keepFrom = kT0 + core::kNsPerSecond;
  o.keepUntil = kT0 + 3 * core::kNsPerSecond;
  Recorder r;
  ProductSink sink(o, r);
  sink.add(po);
  sink.finish();
  ASSERT_EQ(r.s.tt2000.size(), 900u);
  EXPECT_EQ(r.s.tt2000.front(), *o.keepFrom);
  EXPECT_LT(r.s.tt2000.back(), *o.keepUntil);
  for (auto t : r.d.tt2000) {
    EXPECT_GE(t, *o.keepFrom);
    EXPECT_LT(t, *o.keepUntil);
  }
  EXPECT_EQ(sink.summary().samples, 900u);
  EXPECT_EQ(sink.summary().dcValues, r.d.tt2000.size());
}

TEST(ProductSink, UnixTimeCrossesTheLeapSecondMonotonically) {
  const auto po = samples(kT0, 4 * 450);  // 23:59:58 .. 00:00:01 with 23:59:60
  Recorder r;
  ProductSink sink(ProductOptions{}, r);
  sink.add(po);
  sink.finish();
  const std::int64_t unix2017 = 1483228800LL * core::kNsPerSecond;
  std::size_t inLeap = 0;
  for (std::size_t i = 0; i < r.s.unixNs.size(); ++i) {
    if (i) {
      EXPECT_GE(r.s.unixNs[i], r.s.unixNs[i - 1]);
    }
    inLeap += r.s.unixNs[i] == unix2017 - 1;
  }
  EXPECT_EQ(inLeap, 450u);  // the leap second's 450 samples (no other sample falls on .999999999)
}

std::string csvOf(const ProductOptions& o, CsvTime t, const std::vector<Attribute>& comments,
                  const pipeline::PipelineOutput& po) {
  std::FILE* f = std::tmpfile();
  {
    CsvBackend csv(f, nullptr, t, comments);
    ProductSink sink(o, csv);
    sink.add(po);
    sink.finish();
  }
  std::rewind(f);
  std::string text;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
  std::fclose(f);
  return text;
}

TEST(CsvBackend, TimeColumnsAndHeaderComments) {
  const auto po = samples(kT0 + 2 * core::kNsPerSecond, 2);  // 23:59:60.000 and .002222222
  const std::string tt = csvOf(ProductOptions{}, CsvTime::kTt2000, {}, po);
  EXPECT_EQ(tt.substr(0, tt.find('\n')), "tt2000_ns,bx_nt,by_nt,bz_nt,quality");
  const std::string iso = csvOf(ProductOptions{}, CsvTime::kIso, {}, po);
  EXPECT_NE(iso.find("\n2016-12-31T23:59:60.000000000Z,0,0,0,4\n"), std::string::npos) << iso;
  EXPECT_NE(iso.find("\n2016-12-31T23:59:60.002222222Z,"), std::string::npos) << iso;
  const std::string both = csvOf(ProductOptions{}, CsvTime::kBoth, {}, po);
  EXPECT_NE(both.find("time_utc,tt2000_ns,bx_nt"), std::string::npos);
  EXPECT_NE(both.find("2016-12-31T23:59:60.000000000Z," + std::to_string(po.samples[0].time) + ","),
            std::string::npos);
  const std::string commented = csvOf(ProductOptions{}, CsvTime::kTt2000,
                                      {{"frame", AttrValue::str("SR2")},
                                       {"nkern", AttrValue::i64({4096})},
                                       {"line", AttrValue::str("a\nb")}},
                                      po);
  EXPECT_EQ(commented.substr(0, commented.find("tt2000_ns")),
            "# frame: SR2\n# nkern: 4096\n# line: a b\n");
}

}  // namespace
}  // namespace staff::products
