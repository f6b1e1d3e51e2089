// Soak: a sustained max-speed replay through the real staffd (`--replay FIFO --speed max`), fed for
// STAFF_SOAK_SECONDS (default 90) of wall time with a stream that keeps going (the same packets
// with ever later times and sequence counts), a subscriber on every topic. VmRSS is sampled from
// /proc: after the warm-up (queues full, plans made) it must stay flat. Under AddressSanitizer
// (deploy/dev.sh stage_asan) the same run ends with LeakSanitizer's exit check: a leak fails it.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>

#include "reliability/DaemonHarness.hpp"
#include "reliability/FaultStream.hpp"
#include "telemetry/Crc16.hpp"

#if defined(__SANITIZE_ADDRESS__)
#define STAFF_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define STAFF_ASAN 1
#endif
#endif

namespace staff::reliability {
namespace {

using namespace std::chrono_literals;
using transport::test::ChildProcess;
using transport::test::TempDir;

// The packet with its time moved by `dtNs` and its sequence count by `dseq`, CRC made good again.
void shift(std::vector<std::uint8_t>& p, std::int64_t dtNs, int dseq) {
  const std::uint16_t w = static_cast<std::uint16_t>((p[2] << 8) | p[3]);
  const auto seq = static_cast<std::uint16_t>(((w & 0x3FFF) + dseq) % telemetry::kSequenceModulus);
  p[2] = static_cast<std::uint8_t>((w & 0xC000) >> 8 | seq >> 8);
  p[3] = static_cast<std::uint8_t>(seq);
  // CUC: coarse seconds + 2^-16 fine; the shifts used here are whole seconds.
  std::uint32_t coarse = static_cast<std::uint32_t>(p[6]) << 24 |
                         static_cast<std::uint32_t>(p[7]) << 16 |
                         static_cast<std::uint32_t>(p[8]) << 8 | p[9];
  coarse += static_cast<std::uint32_t>(dtNs / 1'000'000'000);
  for (int i = 0; i < 4; ++i) p[6 + i] = static_cast<std::uint8_t>(coarse >> (24 - 8 * i));
  const std::size_t body = p.size() - 2;
  const std::uint16_t crc = telemetry::crc16CcittFalse(std::span(p).first(body));
  p[body] = static_cast<std::uint8_t>(crc >> 8);
  p[body + 1] = static_cast<std::uint8_t>(crc);
}

TEST(Soak, SustainedMaxSpeedReplayKeepsRssFlat) {
  const char* env = std::getenv("STAFF_SOAK_SECONDS");
  const double seconds = env ? std::atof(env) : 90.0;
  ASSERT_GT(seconds, 0.0);
  // One lap: 200 s NBR, 40 s HBR (both calibrations, mode switches every lap), sun pulses every 4
  // s.
  StreamPlan plan;
  plan.segments = {{core::BitRate::kNbr, 200}, {core::BitRate::kHbr, 40}};
  plan.attitudes = {{0.0, 270.0, 66.0}};
  plan.missingPulses.clear();
  plan.spinPeriodChangeAtS = 1e9;
  const auto lap = makeCleanStream(plan);
  constexpr std::int64_t kLapNs = 240'000'000'000;  // the next lap starts where this one ends
  int sciencePerLap = 0, pulsesPerLap = 0;
  for (const auto& p : lap) {
    sciencePerLap += p.type == PacketType::kScience;
    pulsesPerLap += p.type == PacketType::kSunPulse;
  }

  TempDir dir;
  const std::string fifo = dir.file("in.fifo");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string out = dir.ipc("out");
  const std::string cfg =
      writeConfig(dir, dir.ipc("unused"), out, "send_high_water_mark: 0 linger_s: 30");
  ChildProcess staffd({kStaffd, "--replay", fifo, "--speed", "max", "--config", cfg},
                      dir.file("staffd.out"), dir.file("staffd.err"));
  Subscriber sub(out, SubscriberOptions{
                          0, 0ms, "staff.status"});  // status only: the test's memory stays small
  int fd = -1;
  transport::test::waitFor(
      [&] {
        fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
        return fd >= 0 || !staffd.running();
      },
      60s);
  ASSERT_GE(fd, 0) << transport::test::readFile(dir.file("staffd.err"));
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);

  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  std::vector<std::pair<double, std::uint64_t>> rss;  // (s, KiB)
  std::atomic<bool> writing{true};
  std::thread sampler([&] {
    while (writing.load()) {
      rss.emplace_back(elapsed(), vmRssKiB(staffd.pid()));
      std::this_thread::sleep_for(250ms);
    }
  });
  std::uint64_t laps = 0, packets = 0, samples = 0;
  bool ok = true;
  std::vector<std::uint8_t> buf;
  while (ok && elapsed() < seconds) {
    buf.clear();
    for (const auto& p : lap) {
      if (p.type == PacketType::kAttitude && laps > 0) continue;
      std::vector<std::uint8_t> q = p.bytes;
      const int dseq = static_cast<int>(laps % telemetry::kSequenceModulus) *
                       (p.type == PacketType::kScience    ? sciencePerLap
                        : p.type == PacketType::kSunPulse ? pulsesPerLap
                                                          : 0);
      shift(q, static_cast<std::int64_t>(laps) * kLapNs, dseq);
      buf.insert(buf.end(), q.begin(), q.end());
      ++packets;
      samples += static_cast<std::uint64_t>(p.n);
    }
    std::size_t done = 0;
    while (done < buf.size()) {
      const ssize_t n = ::write(fd, buf.data() + done, buf.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        ok = false;
        break;
      }
      done += static_cast<std::size_t>(n);
    }
    ++laps;
  }
  ::close(fd);
  writing = false;
  sampler.join();
  ASSERT_TRUE(ok) << "staffd stopped reading\n"
                  << transport::test::readFile(dir.file("staffd.err"));
  ASSERT_EQ(staffd.wait(600s), 0) << transport::test::readFile(dir.file("staffd.err"));
  ASSERT_TRUE(transport::test::waitFor([&] { return sub.sawFinalStatus(); }, 60s));
  v1::Status last;
  ASSERT_TRUE(last.ParseFromString(sub.last("staff.status")));
  EXPECT_EQ(last.messages_offered(), packets);
  EXPECT_EQ(last.packets_rejected(), 0u);
  ASSERT_EQ(last.spacecraft_size(), 1);
  EXPECT_EQ(last.spacecraft(0).samples_published(), samples);
  // Every lap after the first continues the stream: 2 mode switches a lap, no other segment.
  EXPECT_EQ(last.spacecraft(0).segments(), 2 * laps);

  // RSS: the warm-up is the first half (measured: RSS climbs for about 30 s while the ingest queue
  // fills and the spin model reaches its pulse cap, then stays within ~2 MiB over 150 s); after it,
  // growth stays within a bound that a leak of even one octet per sample (~10 MiB in 45 s) nears
  // and a leak of a buffer per packet exceeds many times over.
  ASSERT_GE(rss.size(), 8u);
  const std::size_t warm = rss.size() / 2;
  std::uint64_t atWarm = rss[warm].second, peak = 0;
  for (std::size_t i = warm; i < rss.size(); ++i) peak = std::max(peak, rss[i].second);
  std::printf(
      "soak: %.0f s, %llu laps, %llu packets, %llu samples (%.0f samples/s); VmRSS %llu KiB after "
      "warm-up, "
      "peak %llu KiB after it, growth %lld KiB; first %llu KiB, last %llu KiB\n",
      seconds, static_cast<unsigned long long>(laps), static_cast<unsigned long long>(packets),
      static_cast<unsigned long long>(samples), static_cast<double>(samples) / seconds,
      static_cast<unsigned long long>(atWarm), static_cast<unsigned long long>(peak),
      static_cast<long long>(peak) - static_cast<long long>(atWarm),
      static_cast<unsigned long long>(rss.front().second),
      static_cast<unsigned long long>(rss.back().second));
  std::printf("soak: VmRSS KiB at each tenth of the run:");
  for (int k = 0; k <= 10; ++k)
    std::printf(" %llu", static_cast<unsigned long long>(rss[(rss.size() - 1) * k / 10].second));
  std::printf("\n");
#ifndef STAFF_ASAN
  // 16 MiB: the allocator's arenas move by a few MiB; the bounded queues are full before the
  // warm-up ends (the writer is always ahead of the daemon).
  EXPECT_LE(peak, atWarm + 16 * 1024) << "RSS grows after the warm-up";
#else
  // Under ASan the quarantine (freed memory held back, up to 256 MiB) grows RSS by design; the leak
  // check at exit is the test here.
  (void)peak;
#endif
}

}  // namespace
}  // namespace staff::reliability
