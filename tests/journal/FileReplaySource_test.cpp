// Tests of transport/FileReplaySource: every candidate packet in file order, pacing at speed X by
// the packets' own times (measured loosely: real timing is for benchmarks), max speed, --start and
// --stop bounds, looping, progress callbacks, stop from another thread.
#include "journal/FileReplaySource.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <thread>

#include "core/Error.hpp"
#include "support/TestSupport.hpp"

namespace staff::transport {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
constexpr std::int64_t kT0 = 800'000'000'000'000'000LL;

std::vector<std::vector<std::uint8_t>> readAll(FileReplaySource& s) {
  std::vector<std::vector<std::uint8_t>> out;
  std::vector<std::uint8_t> p;
  while (!s.done()) {
    if (s.next(p, 1000)) out.push_back(p);
  }
  return out;
}

struct StreamFile {
  test::TempDir dir;
  std::vector<std::vector<std::uint8_t>> packets;
  std::string path = dir.file("stream.raw");
  explicit StreamFile(int seconds) : packets(test::makeStream(seconds, kT0)) {
    test::writeBytes(path, test::concatenate(packets));
  }
};

TEST(FileReplaySource, TrustedTimeIsTheCucTimeOfAnIntactPacket) {
  const auto packets = test::makeStream(2, kT0);
  const core::Tt2000Ns onTheWire = core::cucToTt2000(*core::tt2000ToCuc(kT0));  // 2^-16 s ticks
  EXPECT_EQ(trustedPacketTime(packets[0]), onTheWire);  // attitude, valid from t0
  EXPECT_EQ(trustedPacketTime(packets[1]), onTheWire);  // first science packet
  auto damaged = packets[1];
  damaged[20] ^= 0x01;
  EXPECT_FALSE(trustedPacketTime(damaged));
  EXPECT_FALSE(trustedPacketTime(std::span(packets[1]).first(10)));
}

TEST(FileReplaySource, MaxSpeedReturnsEveryPacketInFileOrderAndReportsProgress) {
  StreamFile f(60);
  ReplayOptions o;
  o.speed = kMaxSpeed;
  o.progressInterval = 0ms;
  std::vector<ReplayProgress> reports;
  FileReplaySource s(f.path, o, [&](const ReplayProgress& p) { reports.push_back(p); });
  const auto t0 = Clock::now();
  const auto got = readAll(s);
  EXPECT_EQ(got, f.packets);
  EXPECT_LT(Clock::now() - t0, 5s);  // 60 s of stream: no pacing at max speed (very loose)
  ASSERT_FALSE(reports.empty());
  EXPECT_TRUE(reports.back().finished);
  EXPECT_DOUBLE_EQ(reports.back().fraction(), 1.0);
  EXPECT_EQ(reports.back().packets, f.packets.size());
  // Progress follows the packets handed out, not the reader's read-ahead buffer.
  EXPECT_EQ(reports.front().bytesRead, f.packets.front().size());
  for (std::size_t i = 1; i < reports.size(); ++i)
    EXPECT_LE(reports[i - 1].bytesRead, reports[i].bytesRead);
}

TEST(FileReplaySource, PacesAtXTimesRealTimeLoosely) {
  StreamFile f(9);  // packet times span 8.3 s (the last sun pulse is at 8.3 s)
  ReplayOptions o;
  o.speed = 10.0;  // about 0.83 s of wall time
  FileReplaySource s(f.path, o);
  const auto t0 = Clock::now();
  const auto got = readAll(s);
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_EQ(got.size(), f.packets.size());
  // Factor-2 bounds only: this is a test, not a benchmark.
  EXPECT_GT(wall, 0.83 / 2);
  EXPECT_LT(wall, 0.83 * 2);
}

TEST(FileReplaySource, StartAndStopBoundsSelectByPacketTime) {
  StreamFile f(20);
  ReplayOptions o;
  o.speed = kMaxSpeed;
  o.start = kT0 + 5 * core::kNsPerSecond;
  o.stop = kT0 + 10 * core::kNsPerSecond;
  FileReplaySource s(f.path, o);
  const auto got = readAll(s);
  std::vector<std::vector<std::uint8_t>> expected;
  for (const auto& p : f.packets) {
    const auto t = trustedPacketTime(p);
    if (*t >= *o.start && *t < *o.stop) expected.push_back(p);
  }
  EXPECT_EQ(got, expected);
  EXPECT_EQ(s.progress().outOfBounds, f.packets.size() - expected.size());
  EXPECT_GT(expected.size(), 5u);
}

TEST(FileReplaySource, DamagedPacketsPassGarbageDoesNot) {
  StreamFile f(5);
  auto packets = f.packets;
  packets[2][15] ^= 0x40;  // CRC now fails: still a candidate, the front end rejects it
  auto bytes = test::concatenate({packets[0], packets[1]});
  const std::vector<std::uint8_t> garbage{0xde, 0xad, 0xbe, 0xef};
  bytes.insert(bytes.end(), garbage.begin(), garbage.end());
  for (std::size_t i = 2; i < packets.size(); ++i)
    bytes.insert(bytes.end(), packets[i].begin(), packets[i].end());
  test::writeBytes(f.path, bytes);
  ReplayOptions o;
  o.speed = kMaxSpeed;
  FileReplaySource s(f.path, o);
  EXPECT_EQ(readAll(s), packets);
  EXPECT_EQ(s.readStats().skippedBytes, garbage.size());
}

TEST(FileReplaySource, LoopStartsAgainUntilStopped) {
  StreamFile f(3);
  ReplayOptions o;
  o.speed = kMaxSpeed;
  o.loop = LoopMode::kLoop;
  FileReplaySource s(f.path, o);
  std::vector<std::uint8_t> p;
  const std::size_t n = f.packets.size();
  for (std::size_t i = 0; i < 3 * n; ++i) {
    ASSERT_TRUE(s.next(p, 1000));
    EXPECT_EQ(p, f.packets[i % n]) << i;
  }
  EXPECT_EQ(s.progress().loops, 2u);
  s.stop();
  EXPECT_FALSE(s.next(p, 1000));
  EXPECT_TRUE(s.done());
}

TEST(FileReplaySource, StopInterruptsAPacedWait) {
  StreamFile f(100);
  ReplayOptions o;
  o.speed = 1.0;  // 100 s of stream
  FileReplaySource s(f.path, o);
  std::vector<std::uint8_t> p;
  ASSERT_TRUE(s.next(p, 1000));  // the first packet is due at once
  ASSERT_TRUE(s.next(p, 1000));  // the second has the same time (science at t0)
  EXPECT_FALSE(s.next(p, 50));   // the next is 0.3 s away: a timeout
  EXPECT_FALSE(s.done());
  std::thread stopper([&] {
    std::this_thread::sleep_for(100ms);
    s.stop();
  });
  const auto t0 = Clock::now();
  while (s.next(p, -1)) {
  }
  stopper.join();
  EXPECT_TRUE(s.done());
  EXPECT_LT(Clock::now() - t0, 20s);  // not the 100 s the stream lasts
}

// Issue 19 item 4: a FIFO held open without data used to block next() in the read for ever.
TEST(FileReplaySource, StopEndsAReadThatWaitsForData) {
  test::TempDir dir;
  const std::string path = dir.file("idle.fifo");
  ASSERT_EQ(::mkfifo(path.c_str(), 0600), 0);
  const int writer = ::open(path.c_str(), O_RDWR | O_NONBLOCK);  // open, never written
  ASSERT_GE(writer, 0);
  ReplayOptions o;
  o.speed = kMaxSpeed;
  FileReplaySource s(path, o);
  std::thread stopper([&] {
    std::this_thread::sleep_for(100ms);
    s.stop();
  });
  const auto t0 = Clock::now();
  std::vector<std::uint8_t> p;
  EXPECT_FALSE(s.next(p, -1));  // waits in the read until the stop
  stopper.join();
  EXPECT_LT(Clock::now() - t0, 5s);
  EXPECT_TRUE(s.done());
  const auto r = s.inputReport();
  EXPECT_EQ(r.end, telemetry::RawInputEnd::kInterrupted);
  EXPECT_EQ(r.stats.bytesRead, 0u);
  ::close(writer);
}

// An input that ends its packets and then skips for ever reports the skipped octets as it goes.
TEST(FileReplaySource, ProgressReportsSkippedOctetsWhileSkipping) {
  StreamFile f(5);
  auto bytes = test::concatenate(f.packets);
  bytes.resize(bytes.size() + (8 << 20), 0);  // 8 MiB of zeros after the packets
  test::writeBytes(f.path, bytes);
  ReplayOptions o;
  o.speed = kMaxSpeed;
  o.progressInterval = 0ms;
  std::vector<ReplayProgress> reports;
  FileReplaySource s(f.path, o, [&](const ReplayProgress& p) { reports.push_back(p); });
  EXPECT_EQ(readAll(s).size(), f.packets.size());
  std::uint64_t whileSkipping = 0;
  for (const auto& r : reports)
    whileSkipping += !r.finished && r.packets == f.packets.size() && r.skippedBytes > 0;
  EXPECT_GT(whileSkipping, 10u);  // one per 64 KiB read, at least
  EXPECT_EQ(reports.back().skippedBytes, 8u << 20);
  const auto problem = telemetry::rawInputProblem(s.inputReport(), {});
  ASSERT_TRUE(problem);
  EXPECT_NE(problem->find("belong to no packet"), std::string::npos) << *problem;
}

TEST(FileReplaySource, MissingFileAndBadOptionsFailAtConstruction) {
  EXPECT_THROW(FileReplaySource("/nonexistent/file.raw", ReplayOptions{}), std::runtime_error);
  EXPECT_THROW(FileReplaySource(test::TempDir().path().string(), ReplayOptions{}),
               std::runtime_error);  // a directory
  StreamFile f(1);
  ReplayOptions o;
  o.speed = 0;
  EXPECT_THROW(FileReplaySource(f.path, o), core::ConfigError);
}

}  // namespace
}  // namespace staff::transport
