// Issue 19 items 4 and 11, issue 14 item 5, with the real staffd and staff: SIGTERM stops every
// mode within 1 s (a live daemon, a replay of /dev/zero, of an open FIFO with no data, of a FIFO
// that sends packets then zeros for ever, of a normal file at its recorded pace); a replay reports
// skipped octets as it goes; every tool (staff decode, calibrate, replay and staffd --replay)
// exits non-zero on a file that holds no valid packet, is cut mid-packet, is a directory, is empty
// or is mostly garbage, saying what the file looks like; staff replay --to exits non-zero when no
// receiver took anything. Each test prints what it measured (docs/reliability.md).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "reliability/AdversarialSupport.hpp"

namespace staff::adversarial {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct Rig {
  TempDir dir;
  std::string config = dir.file("staffd.textproto");
  std::string in = dir.ipc("in"), out = dir.ipc("out");
  std::vector<std::vector<std::uint8_t>> packets = transport::test::makeStream(100);
  std::string good = dir.file("good.dwp");
  Rig() {
    std::ofstream(config)
        << "inputs { endpoint: \"" << in << "\" kind: PULL }\n"
        << "transfer_functions { directory: \"" << STAFF_SOURCE_DIR
        << "/config/transfer-functions\" }\n"
        << "spacecraft { id: 1 }\n"
        // Short kernels: less FFTW planning at the start (a live daemon plans before ready).
        << "calibration { nbr { nkern: 256 } hbr { nkern: 2048 } }\n"
        << "output { endpoint: \"" << out << "\" status_interval_s: 0.2 }\n"
        << "metrics { address: \"127.0.0.1:0\" }\n";
    transport::test::writeBytes(good, transport::test::concatenate(packets));
  }
  std::unique_ptr<ChildProcess> run(const std::string& name, std::vector<std::string> args) {
    return std::make_unique<ChildProcess>(args, dir.file(name + ".out"), dir.file(name + ".err"));
  }
  std::unique_ptr<ChildProcess> replay(const std::string& name, const std::string& file,
                                       std::vector<std::string> extra = {}) {
    std::vector<std::string> a{staffdBin(), "--config", config, "--replay", file};
    a.insert(a.end(), extra.begin(), extra.end());
    return run(name, a);
  }
  std::string err(const std::string& name) {
    return transport::test::readFile(dir.file(name + ".err"));
  }
};

// SIGTERM, then the time until the process exited and its status.
struct Stopped {
  std::optional<int> status;
  double seconds = 0;
};
Stopped sigtermAndWait(ChildProcess& p) {
  const auto t0 = Clock::now();
  p.signal(SIGTERM);
  Stopped s;
  s.status = p.wait(30s);
  s.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return s;
}

// A FIFO held open by the test (read-write, non-blocking: opening it does not wait for staffd, and
// staffd's exit cannot raise SIGPIPE here); optionally a thread writing `head` then zeros for ever.
class Fifo {
 public:
  explicit Fifo(const std::string& path) : path_(path) {
    EXPECT_EQ(::mkfifo(path.c_str(), 0600), 0);
    fd_ = ::open(path.c_str(), O_RDWR | O_NONBLOCK);
    EXPECT_GE(fd_, 0);
  }
  ~Fifo() {
    stop_ = true;
    if (writer_.joinable()) writer_.join();
    ::close(fd_);
  }
  void feed(std::vector<std::uint8_t> head) {
    writer_ = std::thread([this, head = std::move(head)] {
      std::vector<std::uint8_t> zeros(16384, 0);
      std::size_t done = 0;
      while (!stop_) {
        pollfd p{fd_, POLLOUT, 0};
        if (::poll(&p, 1, 50) <= 0) continue;
        const bool inHead = done < head.size();
        const std::uint8_t* data = inHead ? head.data() + done : zeros.data();
        const std::size_t n = inHead ? head.size() - done : zeros.size();
        const ssize_t w = ::write(fd_, data, n);
        if (w > 0) {
          written_ += static_cast<std::uint64_t>(w);
          if (inHead) done += static_cast<std::size_t>(w);
        }
      }
    });
  }
  std::uint64_t written() const { return written_.load(); }

 private:
  std::string path_;
  int fd_ = -1;
  std::thread writer_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> written_{0};
};

bool logged(Rig& r, const std::string& name, const std::string& text) {
  return r.err(name).find(text) != std::string::npos;
}

TEST(StopWithinOneSecond, ALiveDaemon) {
  Rig r;
  const std::uint16_t metrics = transport::test::freeLoopbackPort();
  auto d = r.run("live", {staffdBin(), "--config", r.config, "--metrics",
                          "127.0.0.1:" + std::to_string(metrics)});
  test::CollectingSub sub(r.out);
  // Ready: FFTW planning done, the input read (statuses come before that).
  ASSERT_TRUE(waitFor(
      [&] { return transport::test::httpGet(metrics, "/readyz", 500).status == 200; }, 120s))
      << r.err("live");
  {
    test::PushClient push(r.in);
    for (std::size_t i = 0; i < 30; ++i) push.send(r.packets[i]);
  }
  ASSERT_TRUE(waitFor(
      [&] {
        const auto st = lastStatus(sub);
        return st && st->spacecraft_size() == 1 && st->spacecraft(0).samples_decoded() > 0;
      },
      30s));
  const Stopped s = sigtermAndWait(*d);
  std::printf("SIGTERM, live daemon: exit %d after %.3f s\n", s.status.value_or(-1), s.seconds);
  EXPECT_EQ(s.status, 0) << r.err("live");
  EXPECT_LT(s.seconds, std::chrono::duration<double>(kStopBound).count());
}

TEST(StopWithinOneSecond, AReplayOfDevZeroEndsByItselfSayingWhatItHolds) {
  Rig r;
  const auto t0 = Clock::now();
  auto d = r.replay("zero", "/dev/zero");
  // Ends by itself (no packet in the first 64 KiB); SIGTERM at once must stop it just as well.
  const auto status = d->wait(30s);
  const double alone = std::chrono::duration<double>(Clock::now() - t0).count();
  std::printf("replay of /dev/zero: exit %d after %.3f s from the start, without a signal\n",
              status.value_or(-1), alone);
  EXPECT_EQ(status, 1);
  EXPECT_NE(r.err("zero").find(
                "no CCSDS packet found in the first 64 KiB; this looks like zero octets only"),
            std::string::npos)
      << r.err("zero");
  auto again = r.replay("zero2", "/dev/zero");
  const Stopped s = sigtermAndWait(*again);
  std::printf("replay of /dev/zero, SIGTERM right after the start: exit %d after %.3f s\n",
              s.status.value_or(-1), s.seconds);
  EXPECT_TRUE(s.status == 1 || s.status == 128 + SIGTERM) << r.err("zero2");
  EXPECT_LT(s.seconds, std::chrono::duration<double>(kStopBound).count());
}

TEST(StopWithinOneSecond, AReplayOfAnOpenFifoWithoutData) {
  Rig r;
  Fifo fifo(r.dir.file("idle.fifo"));
  auto d = r.replay("fifo", r.dir.file("idle.fifo"));
  ASSERT_TRUE(waitFor([&] { return logged(r, "fifo", " start ") || !d->running(); }, 30s))
      << r.err("fifo");
  std::this_thread::sleep_for(300ms);  // blocked in its read
  ASSERT_TRUE(d->running()) << r.err("fifo");
  const Stopped s = sigtermAndWait(*d);
  std::printf("SIGTERM, replay of an open FIFO without data: exit %d after %.3f s\n",
              s.status.value_or(-1), s.seconds);
  EXPECT_EQ(s.status, 1) << r.err("fifo");
  EXPECT_NE(r.err("fifo").find("stopped before any octet was read"), std::string::npos)
      << r.err("fifo");
  EXPECT_LT(s.seconds, std::chrono::duration<double>(kStopBound).count());
}

TEST(StopWithinOneSecond, AReplayThatSkipsZerosForEverReportsThemAsItGoes) {
  Rig r;
  Fifo fifo(r.dir.file("zeros.fifo"));
  const std::vector<std::vector<std::uint8_t>> first(r.packets.begin(), r.packets.begin() + 10);
  fifo.feed(transport::test::concatenate(first));  // packets, then zeros without end
  auto d = r.replay("skip", r.dir.file("zeros.fifo"));
  // Progress with the skipped octets growing, while no packet comes any more.
  ASSERT_TRUE(waitFor(
      [&] {
        return logged(r, "skip", "replay_progress packets=10 skipped_bytes=") || !d->running();
      },
      30s))
      << r.err("skip");
  ASSERT_TRUE(d->running()) << r.err("skip");
  const Stopped s = sigtermAndWait(*d);
  std::printf(
      "SIGTERM, replay of a FIFO of 10 packets then zeros (%.1f MB written): exit %d after %.3f "
      "s\n",
      static_cast<double>(fifo.written()) / 1e6, s.status.value_or(-1), s.seconds);
  EXPECT_EQ(s.status, 1) << r.err("skip");
  EXPECT_NE(r.err("skip").find("belong to no packet, more than the limit of 10.0%"),
            std::string::npos)
      << r.err("skip");
  EXPECT_LT(s.seconds, std::chrono::duration<double>(kStopBound).count());
}

// Once the replay runs: its first packet has been through the pipeline (segment_start logged),
// whose first push plans the deconvolver's FFTs (FFTW_MEASURE, seconds on a loaded machine: a stop
// requested during that planning waits for it; docs/reliability.md says so).
TEST(StopWithinOneSecond, APacedReplayOfANormalFile) {
  Rig r;
  auto d = r.replay("paced", r.good, {"--speed", "1"});  // 100 s of stream
  ASSERT_TRUE(waitFor([&] { return logged(r, "paced", " segment_start ") || !d->running(); }, 60s))
      << r.err("paced");
  std::this_thread::sleep_for(500ms);
  ASSERT_TRUE(d->running()) << r.err("paced");
  const Stopped s = sigtermAndWait(*d);
  std::printf("SIGTERM, replay of a normal file at --speed 1: exit %d after %.3f s\n",
              s.status.value_or(-1), s.seconds);
  EXPECT_EQ(s.status, 0) << r.err("paced");
  EXPECT_LT(s.seconds, std::chrono::duration<double>(kStopBound).count());
}

// The wrong files of issue 19 item 11 and issue 14 item 5, with what each tool must say.
struct WrongFile {
  std::string name;
  std::string path;
  std::string says;
};

std::vector<WrongFile> wrongFiles(Rig& r) {
  std::vector<WrongFile> w;
  {
    std::vector<std::uint8_t> noise(100 * 1024);
    std::mt19937 rng(11);
    for (auto& b : noise) b = static_cast<std::uint8_t>(rng());
    transport::test::writeBytes(r.dir.file("random.bin"), noise);
    // Whether the reader gives up at 64 KiB or ends at a long claimed length: no packet, and what
    // it is.
    w.push_back(
        {"random bytes", r.dir.file("random.bin"),
         "no CCSDS packet in its 102400 octets; this looks like random-looking binary data"});
  }
  {
    auto bytes = transport::test::concatenate(r.packets);
    bytes.resize(bytes.size() - 100);
    transport::test::writeBytes(r.dir.file("cut.dwp"), bytes);
    w.push_back(
        {"a file cut mid-packet", r.dir.file("cut.dwp"), "it ends inside a packet: the last"});
  }
  fs::create_directories(r.dir.file("adir"));
  w.push_back({"a directory", r.dir.file("adir"), "is a directory, not a raw packet file"});
  transport::test::writeBytes(r.dir.file("empty.dwp"), {});
  w.push_back(
      {"a 0-byte file", r.dir.file("empty.dwp"), "the input is empty (0 octets): no packet"});
  {
    std::ofstream csv(r.dir.file("truth.csv"));
    csv << "tt2000_ns,bx_nt,by_nt,bz_nt,quality\n";
    for (int i = 0; i < 3000; ++i)
      csv << 800000000000000000LL + 40000000LL * i << ",1.5,-2.25,0.125,0\n";
    w.push_back({"CSV text", r.dir.file("truth.csv"),
                 "this looks like CSV text (first line 'tt2000_ns,bx_nt,by_nt,bz_nt,quality')"});
  }
  {
    // 20 % garbage between the packets: over the default limit of 10 %.
    std::vector<std::uint8_t> bytes;
    for (const auto& p : r.packets) {
      bytes.insert(bytes.end(), p.begin(), p.end());
      bytes.insert(bytes.end(), p.size() / 4, 0x00);
    }
    transport::test::writeBytes(r.dir.file("garbage.dwp"), bytes);
    w.push_back({"20% garbage", r.dir.file("garbage.dwp"),
                 "belong to no packet, more than the limit of 10.0%"});
  }
  return w;
}

TEST(WrongInput, StaffdReplayExitsNonZeroSayingWhatTheFileHolds) {
  Rig r;
  for (const auto& w : wrongFiles(r)) {
    auto d = r.replay("wrong", w.path);
    const auto status = d->wait(60s);
    EXPECT_EQ(status, 1) << w.name << "\n" << r.err("wrong");
    const std::string err = r.err("wrong");
    EXPECT_NE(err.find(w.says), std::string::npos) << w.name << "\n" << err;
    EXPECT_EQ(err.find("stopped cleanly"), std::string::npos) << w.name;
    const auto last = err.rfind("staffd: ");
    std::printf("staffd --replay, %s: exit %d: %s", w.name.c_str(), status.value_or(-1),
                last == std::string::npos ? "\n" : err.substr(last).c_str());
  }
  auto ok = r.replay("good", r.good);
  EXPECT_EQ(ok->wait(60s), 0) << r.err("good");
  auto lenient = r.replay("lenient", r.dir.file("garbage.dwp"), {"--max-skipped-fraction", "0.5"});
  EXPECT_EQ(lenient->wait(60s), 0) << r.err("lenient");
}

TEST(WrongInput, EveryStaffToolExitsNonZeroSayingWhatTheFileHolds) {
  Rig r;
  // A receiver for staff replay --to, so that delivery is not what fails.
  void* ctx = zmq_ctx_new();
  void* pull = zmq_socket(ctx, ZMQ_PULL);
  const std::string endpoint = r.dir.ipc("replay-to");
  ASSERT_EQ(zmq_bind(pull, endpoint.c_str()), 0);
  std::atomic<bool> draining{true};
  std::thread drain([&] {
    while (draining) {
      zmq_pollitem_t item{pull, 0, ZMQ_POLLIN, 0};
      if (zmq_poll(&item, 1, 50) <= 0) continue;
      zmq_msg_t m;
      zmq_msg_init(&m);
      zmq_msg_recv(&m, pull, 0);
      zmq_msg_close(&m);
    }
  });
  const std::vector<std::pair<std::string, std::vector<std::string>>> tools = {
      {"decode", {staffBin(), "decode"}},
      {"calibrate",
       {staffBin(), "calibrate", "--config", r.config, "--quiet", "--out", r.dir.file("cal.csv")}},
      {"replay",
       {staffBin(), "replay", "--to", endpoint, "--speed", "max", "--quiet", "--linger", "2"}},
  };
  const auto files = wrongFiles(r);
  for (const auto& [tool, base] : tools) {
    for (const auto& w : files) {
      auto args = base;
      args.insert(args.begin() + 2, w.path);
      auto p = r.run(tool, args);
      const auto status = p->wait(60s);
      EXPECT_EQ(status, 1) << tool << ", " << w.name << "\n" << r.err(tool);
      std::printf("staff %s, %s: exit %d\n", tool.c_str(), w.name.c_str(), status.value_or(-1));
      const std::string err = r.err(tool);
      EXPECT_NE(err.find("staff " + tool + ": " + w.path + ": "), std::string::npos)
          << tool << ", " << w.name << "\n"
          << err;
      EXPECT_NE(err.find(w.says), std::string::npos) << tool << ", " << w.name << "\n" << err;
    }
    auto args = base;
    args.insert(args.begin() + 2, r.good);
    auto ok = r.run(tool + "-good", args);
    EXPECT_EQ(ok->wait(60s), 0) << tool << "\n" << r.err(tool + "-good");
  }
  draining = false;
  drain.join();
  const int linger = 0;
  zmq_setsockopt(pull, ZMQ_LINGER, &linger, sizeof linger);
  zmq_close(pull);
  zmq_ctx_term(ctx);
}

TEST(WrongInput, StaffReplayToNobodyExitsNonZero) {
  Rig r;
  const auto t0 = Clock::now();
  auto p = r.run("nobody", {staffBin(), "replay", r.good, "--to", r.dir.ipc("nobody-listens"),
                            "--speed", "max", "--quiet", "--linger", "0.5"});
  const auto status = p->wait(60s);
  EXPECT_EQ(status, 1) << r.err("nobody");
  const std::string err = r.err("nobody");
  EXPECT_NE(err.find("nothing was accepted downstream: no receiver completed a connection"),
            std::string::npos)
      << err;
  std::printf(
      "staff replay --to an endpoint nobody listens on, --linger 0.5: exit %d after %.2f s\n",
      status.value_or(-1), std::chrono::duration<double>(Clock::now() - t0).count());
}

}  // namespace
}  // namespace staff::adversarial
