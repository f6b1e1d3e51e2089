// Deterministic numerics (issue 17): the output bits depend on the input and the configuration
// only. `staff calibrate` gives the same file from run to run, and `staffd --replay` publishes
// exactly the samples of `staff calibrate`, bit for bit, on a stream with NBR -> HBR (coarse
// deltas) -> HBR (16-bit words) -> NBR, sun pulses missing and delivered late, and a late attitude.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "pipeline/AnalyticStream.hpp"
#include "reliability/DaemonHarness.hpp"

namespace staff {
namespace {

using namespace std::chrono_literals;
using pipeline::testing::StreamSegment;
using transport::test::ChildProcess;
using transport::test::TempDir;
using cd = std::complex<double>;

constexpr const char* kStaff = STAFF_CLI;

std::vector<std::uint8_t> multiSegmentStream() {
  pipeline::testing::StreamSpec spec;
  StreamSegment coarse{core::BitRate::kHbr, 12.0, 0.0, telemetry::Compression::kCoarseDelta12, 1};
  StreamSegment raw{core::BitRate::kHbr, 12.0, 0.0, telemetry::Compression::kRaw16, 0, false};
  spec.segments = {{core::BitRate::kNbr, 70.0, 0.0}, coarse, raw, {core::BitRate::kNbr, 50.0, 2.0}};
  for (int i = 2; i < 36; i += 5) spec.dropPulses.insert(spec.dropPulses.end(), {i, i + 1});
  spec.pulseDelayS = 1.3;  // sun-pulse packets arrive after the science of the same time
  spec.attitudeAtS = 15.0;
  spec.attitudeDelayS = 20.0;
  spec.tones = {{Eigen::Vector3cd(cd(22, 0), cd(-8, 0), cd(4, 0)), 0.0},
                {Eigen::Vector3cd(cd(1, 0), cd(0, 1), cd(0.3, 0)), 2.2}};
  const auto stream =
      pipeline::testing::makeStream(spec, frames::FrameChain{frames::FrameChainConfig{}});
  std::vector<std::uint8_t> bytes;
  for (const auto& p : stream.packets) bytes.insert(bytes.end(), p.begin(), p.end());
  return bytes;
}

// The staff.sc1.wf.<frame> samples of `staffd --replay` on `bytes`, fed through a FIFO once the
// subscriber has the first status (so that it misses nothing).
std::vector<test::CsvRow> replay(const TempDir& dir, const std::string& cfg,
                                 const std::vector<std::uint8_t>& bytes, const std::string& frame) {
  const std::string fifo = dir.file("in.fifo");
  EXPECT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  ChildProcess staffd({reliability::kStaffd, "--replay", fifo, "--speed", "max", "--config", cfg},
                      dir.file("staffd.out"), dir.file("staffd.err"));
  reliability::Subscriber sub(dir.ipc("out"));
  int fd = -1;
  transport::test::waitFor(
      [&] {
        fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
        return fd >= 0 || !staffd.running();
      },
      60s);
  std::vector<test::CsvRow> rows;
  if (fd < 0) {
    ADD_FAILURE() << transport::test::readFile(dir.file("staffd.err"));
    return rows;
  }
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
  EXPECT_TRUE(transport::test::waitFor([&] { return sub.count("staff.status") > 0; }, 60s));
  for (std::size_t done = 0; done < bytes.size();) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    done += static_cast<std::size_t>(n);
  }
  ::close(fd);
  EXPECT_EQ(staffd.wait(300s), 0) << transport::test::readFile(dir.file("staffd.err"));
  EXPECT_TRUE(transport::test::waitFor([&] { return sub.sawFinalStatus(); }, 60s));
  const auto all = sub.take();
  const auto it = all.find("staff.sc1.wf." + frame);
  if (it == all.end()) return rows;
  for (const auto& b : test::parseAll<v1::WaveformBlock>(it->second)) {
    EXPECT_EQ(b.header().first_sample_index(), rows.size());
    for (int i = 0; i < b.bx_nt_size(); ++i)
      rows.push_back(
          test::CsvRow{b.tt2000_ns(i), {b.bx_nt(i), b.by_nt(i), b.bz_nt(i)}, b.quality(i)});
  }
  return rows;
}

// Equal bits, or both NaN (the CSV writes "nan" for every NaN).
bool sameBits(double a, double b) {
  return (std::isnan(a) && std::isnan(b)) || std::memcmp(&a, &b, sizeof a) == 0;
}

TEST(StaffdDeterminism, ReplayEqualsStaffCalibrateBitForBitAndRunsRepeat) {
  TempDir dir;
  const std::string cfg =
      reliability::writeConfig(dir, dir.ipc("unused"), dir.ipc("out"), "send_high_water_mark: 0");
  const std::string file = dir.file("stream.dwp");
  const auto bytes = multiSegmentStream();
  transport::test::writeBytes(file, bytes);

  // staff calibrate twice, separate processes: the same file, byte for byte.
  std::string first;
  for (int run = 0; run < 2; ++run) {
    const std::string out = dir.file("cal" + std::to_string(run) + ".csv");
    ChildProcess cal(
        {kStaff, "calibrate", file, "--config", cfg, "--frame", "sr2", "--out", out, "--quiet"},
        dir.file("cal.out"), dir.file("cal.err"));
    ASSERT_EQ(cal.wait(300s), 0) << transport::test::readFile(dir.file("cal.err"));
    const std::string text = transport::test::readFile(out);
    if (run == 0)
      first = text;
    else
      EXPECT_TRUE(text == first) << "two runs of staff calibrate wrote different files";
  }
  const auto ref = test::readCalibrateCsv(dir.file("cal0.csv"));
  ASSERT_GT(ref.size(), 10000u);

  const auto got = replay(dir, cfg, bytes, "sr2");
  ASSERT_EQ(got.size(), ref.size());
  std::size_t extrapolated = 0;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    ASSERT_EQ(got[i].t, ref[i].t) << i;
    ASSERT_EQ(got[i].q, ref[i].q) << i << ": " << core::qualityFlagNames(got[i].q) << " vs "
                                  << core::qualityFlagNames(ref[i].q);
    for (int c = 0; c < 3; ++c)
      ASSERT_TRUE(sameBits(got[i].b[c], ref[i].b[c]))
          << i << " component " << c << ": " << got[i].b[c] << " vs " << ref[i].b[c];
    extrapolated += (ref[i].q & core::kSpinPhaseExtrapolated) ? 1 : 0;
  }
  EXPECT_GT(extrapolated, 0u);  // the missing pulses are in the comparison
  std::printf("%zu SR2 samples bit-identical (%zu with the spin phase extrapolated)\n", ref.size(),
              extrapolated);
}

}  // namespace
}  // namespace staff
