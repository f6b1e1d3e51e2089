// staffd under a Type=notify systemd unit (issue 16 item 2): the test plays systemd's part, a
// datagram socket named by NOTIFY_SOCKET with WATCHDOG_USEC set, and checks what staffd sends:
// READY=1 once /readyz answers 200, WATCHDOG=1 at half the watchdog period, STATUS= lines with
// packets, spacecraft and rate, STOPPING=1 at SIGTERM, then a clean exit.
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "StaffdClients.hpp"
#include "support/TestSupport.hpp"

namespace staff {
namespace {

using namespace std::chrono_literals;
using transport::test::ChildProcess;
using transport::test::TempDir;
using Clock = std::chrono::steady_clock;

// systemd's end of the protocol: an AF_UNIX datagram socket, one notification per datagram.
class NotifySocket {
 public:
  explicit NotifySocket(const std::string& path) : path_(path) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strncpy(a.sun_path, path.c_str(), sizeof a.sun_path - 1);
    EXPECT_EQ(::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a), 0) << std::strerror(errno);
  }
  ~NotifySocket() { ::close(fd_); }

  struct Note {
    Clock::time_point at;
    std::string text;
  };
  // Reads the datagrams that arrive within `timeout`, until `until` holds for one of them.
  template <class Pred>
  bool readUntil(std::vector<Note>& notes, std::chrono::milliseconds timeout, Pred until) {
    const auto end = Clock::now() + timeout;
    while (Clock::now() < end) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 20) <= 0) continue;
      char buf[4096];
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) continue;
      notes.push_back({Clock::now(), std::string(buf, static_cast<std::size_t>(n))});
      if (until(notes.back().text)) return true;
    }
    return false;
  }

 private:
  std::string path_;
  int fd_ = -1;
};

bool has(const std::string& note, const std::string& assignment) {
  std::istringstream in(note);
  std::string line;
  while (std::getline(in, line))
    if (line == assignment || (assignment.ends_with('=') && line.starts_with(assignment)))
      return true;
  return false;
}

TEST(StaffdNotify, ReadyWatchdogStatusStoppingInOrder) {
  TempDir dir;
  const std::string in = dir.ipc("in"), out = dir.ipc("out");
  const std::uint16_t metricsPort = transport::test::freeLoopbackPort();
  const std::string config = dir.file("staffd.textproto");
  std::ofstream(config) << "inputs { endpoint: \"" << in << "\" kind: PULL }\n"
                        << "transfer_functions { directory: \"" << STAFF_SOURCE_DIR
                        << "/config/transfer-functions\" }\n"
                        << "spacecraft { id: 1 }\n"
                        << "output { endpoint: \"" << out << "\" status_interval_s: 0.5 }\n"
                        << "metrics { address: \"127.0.0.1:" << metricsPort << "\" }\n";
  NotifySocket sock(dir.file("notify"));
  // WatchdogSec=1: staffd pings every 0.5 s. The child inherits the environment.
  ::setenv("NOTIFY_SOCKET", dir.file("notify").c_str(), 1);
  ::setenv("WATCHDOG_USEC", "1000000", 1);
  ::unsetenv("WATCHDOG_PID");
  const auto started = Clock::now();
  ChildProcess staffd({STAFFD_BIN, "--config", config}, dir.file("staffd.out"),
                      dir.file("staffd.err"));
  ::unsetenv("NOTIFY_SOCKET");
  ::unsetenv("WATCHDOG_USEC");
  auto log = [&] { return transport::test::readFile(dir.file("staffd.err")); };

  std::vector<NotifySocket::Note> notes;
  ASSERT_TRUE(sock.readUntil(notes, 30s, [](const std::string& n) { return has(n, "READY=1"); }))
      << log();
  const double readyS = std::chrono::duration<double>(notes.back().at - started).count();
  std::printf("staffd: READY=1 %.3f s after exec (ESTIMATE plans, no wisdom)\n", readyS);
  // READY=1 comes with the first STATUS= line, and only once the daemon answers ready.
  EXPECT_TRUE(has(notes.back().text, "STATUS=live: 0 packets, 0 rejected; sc1 no data"))
      << notes.back().text;
  EXPECT_EQ(transport::test::httpGet(metricsPort, "/readyz").status, 200);
  const std::size_t readyAt = notes.size() - 1;

  // Idle: the watchdog keeps coming, at half the period (the bound leaves room for a loaded
  // machine).
  ASSERT_TRUE(sock.readUntil(notes, 5s, [&, n = 0](const std::string& t) mutable {
    return has(t, "WATCHDOG=1") && ++n == 4;
  })) << log();

  // Packets of spacecraft 1: a STATUS= line names them, the spacecraft and its rate.
  {
    test::PushClient push(in);
    for (const auto& p : transport::test::makeStream(20)) push.send(p);
  }
  ASSERT_TRUE(sock.readUntil(notes, 20s,
                             [](const std::string& t) {
                               return has(t, "STATUS=") && t.find("sc1 NBR") != std::string::npos &&
                                      t.find("live: 0 packets") == std::string::npos;
                             }))
      << (notes.empty() ? std::string("no notification") : notes.back().text) << "\n"
      << log();

  staffd.signal(SIGTERM);
  ASSERT_TRUE(sock.readUntil(notes, 10s, [](const std::string& t) { return has(t, "STOPPING=1"); }))
      << log();
  ASSERT_EQ(staffd.wait(30s), 0) << log();
  sock.readUntil(notes, 200ms, [](const std::string&) { return false; });

  // The sequence: READY=1 exactly once, STOPPING=1 exactly once and after it, nothing after it.
  int ready = 0, stopping = 0;
  std::size_t stopAt = 0;
  for (std::size_t i = 0; i < notes.size(); ++i) {
    ready += has(notes[i].text, "READY=1");
    if (has(notes[i].text, "STOPPING=1")) {
      ++stopping;
      stopAt = i;
    }
  }
  EXPECT_EQ(ready, 1);
  EXPECT_EQ(stopping, 1);
  EXPECT_GT(stopAt, readyAt);
  EXPECT_EQ(stopAt, notes.size() - 1) << "notifications after STOPPING=1: " << notes.back().text;
  // Between READY and STOPPING no watchdog gap reached the period (1 s) systemd would kill at.
  Clock::time_point last = notes[readyAt].at;
  double worst = 0.0;
  for (std::size_t i = readyAt + 1; i < stopAt; ++i)
    if (has(notes[i].text, "WATCHDOG=1")) {
      worst = std::max(worst, std::chrono::duration<double>(notes[i].at - last).count());
      last = notes[i].at;
    }
  std::printf("staffd: largest gap between WATCHDOG=1 notifications %.3f s (period 1 s)\n", worst);
  EXPECT_LT(worst, 1.0);
}

}  // namespace
}  // namespace staff
