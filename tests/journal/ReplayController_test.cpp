// Tests of transport/ReplayController with the FileReplaySource it controls: seeks back (by the
// time index) and forward (skipping) hand on exactly the packets from the target on; a pause
// holds the reader and the output gate, resume goes on with nothing lost; a speed change applies
// at once; refusals (bounds, speed, a FIFO going back, an ended input, shutdown) say why.
#include "journal/ReplayController.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <thread>

#include "journal/FileReplaySource.hpp"
#include "support/TestSupport.hpp"

namespace staff::transport {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
constexpr std::int64_t kT0 = 800'000'000'000'000'000LL;
constexpr std::int64_t kS = core::kNsPerSecond;
using Packets = std::vector<std::vector<std::uint8_t>>;

struct StreamFile {
  test::TempDir dir;
  Packets packets;
  std::string path = dir.file("stream.raw");
  explicit StreamFile(int seconds) : packets(test::makeStream(seconds, kT0)) {
    test::writeBytes(path, test::concatenate(packets));
  }
  // The reference: the packets a seek to t hands on, the first in file order of time >= t and
  // every one after it.
  Packets from(core::Tt2000Ns t) const {
    for (std::size_t i = 0; i < packets.size(); ++i) {
      const auto pt = trustedPacketTime(packets[i]);
      if (pt && *pt >= t)
        return Packets(packets.begin() + static_cast<std::ptrdiff_t>(i), packets.end());
    }
    return {};
  }
  std::uint64_t bytesOf(std::size_t n) const {
    std::uint64_t b = 0;
    for (std::size_t i = 0; i < n; ++i) b += packets[i].size();
    return b;
  }
};

ReplayOptions maxSpeed() {
  ReplayOptions o;
  o.speed = kMaxSpeed;
  return o;
}

// A file, a controller and the source it controls, at max speed unless told.
struct Controlled {
  StreamFile f;
  ReplayController ctl;
  FileReplaySource s;
  explicit Controlled(int seconds, double speed = kMaxSpeed)
      : f(seconds), ctl(speed), s(f.path, [speed] {
          ReplayOptions o;
          o.speed = speed;
          return o;
        }()) {
    s.setController(&ctl);
  }
};

Packets take(FileReplaySource& s, std::size_t n) {
  Packets out;
  std::vector<std::uint8_t> p;
  while (out.size() < n && !s.done())
    if (s.next(p, 1000)) out.push_back(p);
  return out;
}

Packets rest(FileReplaySource& s) {
  return take(s, SIZE_MAX);
}

TEST(ReplayController, StatusSaysWhereTheReaderIs) {
  Controlled c(20);
  auto& [f, ctl, s] = c;
  take(s, 7);
  const auto st = ctl.status();
  EXPECT_EQ(st.state, ReplayState::kPlaying);
  ASSERT_EQ(st.inputs.size(), 1u);
  EXPECT_EQ(st.inputs[0].path, f.path);
  EXPECT_EQ(st.inputs[0].packets, 7u);
  EXPECT_EQ(st.inputs[0].byteOffset, f.bytesOf(7));
  EXPECT_EQ(st.inputs[0].packetTime, trustedPacketTime(f.packets[6]));
  EXPECT_EQ(st.inputs[0].fileSize, f.bytesOf(f.packets.size()));
  EXPECT_TRUE(st.inputs[0].seekable);
  rest(s);
  EXPECT_EQ(ctl.status().state, ReplayState::kFinished);
  EXPECT_TRUE(ctl.status().inputs[0].finished);
}

TEST(ReplayController, SeekBackHandsOnEveryPacketFromTheTarget) {
  Controlled c(30);
  auto& [f, ctl, s] = c;
  take(s, 25);
  EXPECT_EQ(s.seekEpoch(), 0u);
  const core::Tt2000Ns target = kT0 + 5 * kS + kS / 2;  // between two science packets
  const auto r = ctl.seek(target, 0ms);                 // applied at the next read
  ASSERT_TRUE(r.ok) << r.error;
  const auto got = rest(s);
  EXPECT_EQ(s.seekEpoch(), 1u);
  EXPECT_EQ(got, f.from(target));
  EXPECT_EQ(ctl.status().inputs[0].seeks, 1u);
}

TEST(ReplayController, SeekForwardSkipsToTheTarget) {
  Controlled c(40);
  auto& [f, ctl, s] = c;
  take(s, 3);
  const core::Tt2000Ns target = kT0 + 30 * kS;
  ASSERT_TRUE(ctl.seek(target, 0ms).ok);
  EXPECT_EQ(rest(s), f.from(target));
  EXPECT_EQ(s.seekEpoch(), 1u);
  // Two seeks before a read: the later one counts.
  Controlled c2(20);
  auto& [g, ctl2, s2] = c2;
  take(s2, 15);
  ASSERT_TRUE(ctl2.seek(kT0 + 2 * kS, 0ms).ok);
  ASSERT_TRUE(ctl2.seek(kT0 + 9 * kS, 0ms).ok);
  EXPECT_EQ(rest(s2), g.from(kT0 + 9 * kS));
}

// seek() waits for the reader, then says where it went.
TEST(ReplayController, SeekFromAnotherThreadReportsTheOffset) {
  Controlled c(30, 5.0);  // paced: the reader waits in next() between packets, woken by requests
  auto& [f, ctl, s] = c;
  take(s, 4);
  std::atomic<bool> done{false};
  Packets after;
  std::thread reader([&] {
    std::vector<std::uint8_t> p;
    while (!done.load() && after.size() < 3)
      if (s.next(p, 100) && s.seekEpoch() == 1) after.push_back(p);  // those after the seek
  });
  const auto r = ctl.seek(kT0 + kS / 2, 2s);  // inside what was read: back by the index
  test::waitFor([&] { return after.size() >= 1; }, 5s);
  done.store(true);
  reader.join();
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_NE(r.detail.find("read again from byte"), std::string::npos) << r.detail;
  ASSERT_FALSE(after.empty());
  EXPECT_EQ(after.front(), f.from(kT0 + kS / 2).front());
}

TEST(ReplayController, PauseHoldsTheReaderAndResumeLosesNothing) {
  Controlled c(20, 20.0);  // 20 s of stream in about 1 s
  auto& [f, ctl, s] = c;
  std::atomic<std::size_t> count{0};
  Packets got;
  std::thread reader([&] {
    std::vector<std::uint8_t> p;
    while (!s.done())
      if (s.next(p, 100)) {
        got.push_back(p);
        count.store(got.size());
      }
  });
  ASSERT_TRUE(test::waitFor([&] { return count.load() >= 3; }, 5s));
  ASSERT_TRUE(ctl.pause(1s).ok);
  EXPECT_EQ(ctl.status().state, ReplayState::kPaused);
  std::this_thread::sleep_for(50ms);  // a packet handed on just before the pause may land
  const std::size_t held = count.load();
  std::this_thread::sleep_for(500ms);  // 10 s of stream at 20x
  EXPECT_EQ(count.load(), held) << "packets handed on while paused";
  ASSERT_TRUE(ctl.resume().ok);
  reader.join();
  EXPECT_EQ(got, f.packets);  // in order, none lost or repeated
}

TEST(ReplayController, ASpeedChangeAppliesToTheWaitingReader) {
  Controlled c(600, 1.0);  // 10 minutes of stream at 1x
  auto& [f, ctl, s] = c;
  take(s, 2);
  ASSERT_TRUE(ctl.setSpeed(kMaxSpeed).ok);
  const auto t0 = Clock::now();
  const auto got = rest(s);
  EXPECT_LT(Clock::now() - t0, 30s);  // instead of ten minutes (very loose: a shared machine)
  EXPECT_EQ(got.size(), f.packets.size() - 2);
  EXPECT_FALSE(std::isfinite(ctl.status().speed));
}

TEST(ReplayController, PauseWaitsForTheOutputAndHoldsIt) {
  ReplayController ctl(1.0);
  ctl.enterOutput();  // a worker inside an item
  auto r = ctl.pause(100ms);
  EXPECT_TRUE(r.ok);
  EXPECT_NE(r.detail.find("still inside"), std::string::npos) << r.detail;
  ctl.leaveOutput();
  r = ctl.pause(1s);
  EXPECT_NE(r.detail.find("already paused"), std::string::npos) << r.detail;
  std::atomic<bool> entered{false};
  std::thread worker([&] {
    ctl.enterOutput();  // the next item waits here
    entered.store(true);
    ctl.leaveOutput();
  });
  std::this_thread::sleep_for(200ms);
  EXPECT_FALSE(entered.load());
  ASSERT_TRUE(ctl.resume().ok);
  worker.join();
  EXPECT_TRUE(entered.load());
  // shutdown releases a paused worker for good.
  ctl.pause(0ms);
  std::thread last([&] {
    ctl.enterOutput();
    ctl.leaveOutput();
  });
  ctl.shutdown();
  last.join();
  EXPECT_FALSE(ctl.pause(0ms).ok);
}

TEST(ReplayController, RefusalsSayWhy) {
  ReplayController bounded(1.0, kT0 + 10 * kS, kT0 + 20 * kS);
  auto r = bounded.seek(kT0 + 5 * kS, 0ms);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("--start"), std::string::npos) << r.error;
  r = bounded.seek(kT0 + 20 * kS, 0ms);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("--stop"), std::string::npos) << r.error;
  r = bounded.setSpeed(0.0);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("positive"), std::string::npos) << r.error;
  EXPECT_FALSE(bounded.setSpeed(-2.0).ok);
  // An input read to its end: nothing to seek in.
  Controlled c(5);
  auto& [f, ctl, s] = c;
  rest(s);
  r = ctl.seek(kT0, 0ms);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("ended"), std::string::npos) << r.error;
}

// A FIFO cannot go back: a seek to a time already read is refused; forward it skips.
TEST(ReplayController, AFifoSeeksForwardOnly) {
  test::TempDir dir;
  const std::string fifo = dir.file("in.fifo");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const Packets packets = test::makeStream(2000, kT0);  // large enough for the reader's chunks
  const auto bytes = test::concatenate(packets);
  ReplayController ctl(kMaxSpeed);
  FileReplaySource s(fifo, maxSpeed());
  s.setController(&ctl);
  std::atomic<bool> go{false};
  std::thread writer([&] {
    std::ofstream w(fifo, std::ios::binary);  // the source opened it (non-blocking) already
    const auto half = static_cast<std::streamsize>(bytes.size() / 2);
    w.write(reinterpret_cast<const char*>(bytes.data()), half);
    w.flush();
    while (!go.load()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    w.write(reinterpret_cast<const char*>(bytes.data()) + half,
            static_cast<std::streamsize>(bytes.size()) - half);
  });
  take(s, 10);
  EXPECT_FALSE(ctl.status().inputs[0].seekable);
  auto r = ctl.seek(kT0 + kS, 0ms);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("not seekable"), std::string::npos) << r.error;
  const core::Tt2000Ns ahead = kT0 + 1900 * kS;
  r = ctl.seek(ahead, 0ms);
  EXPECT_TRUE(r.ok) << r.error;
  go.store(true);
  const auto got = rest(s);
  writer.join();
  ASSERT_FALSE(got.empty());
  EXPECT_GE(*trustedPacketTime(got.front()), ahead);
  EXPECT_EQ(got.back(), packets.back());
}

}  // namespace
}  // namespace staff::transport
