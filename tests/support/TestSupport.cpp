// Transport test helpers.
#include "support/TestSupport.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <fstream>
#include <sstream>
#include <thread>

#include "telemetry/PacketEncoder.hpp"

extern char** environ;

namespace staff::transport::test {
namespace {
std::atomic<int> gTempCounter{0};
}

TempDir::TempDir() {
  // Short names: ipc paths must stay below 107 octets.
  path_ = std::filesystem::path(::testing::TempDir()) /
          ("st" + std::to_string(::getpid()) + "_" + std::to_string(gTempCounter++));
  std::filesystem::remove_all(path_);
  std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

std::uint16_t freeLoopbackPort() {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  socklen_t len = sizeof a;
  std::uint16_t port = 0;
  if (::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
      ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len) == 0)
    port = ntohs(a.sin_port);
  ::close(s);
  return port;
}

HttpResult httpGet(std::uint16_t port, const std::string& path, int timeoutMs) {
  HttpResult r;
  const int s = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (s < 0) return r;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(port);
  if (::connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(s);
    return r;
  }
  const std::string req =
      "GET " + path + " HTTP/1.0\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
  if (::send(s, req.data(), req.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(req.size())) {
    ::close(s);
    return r;
  }
  std::string response;
  char buf[8192];
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeoutMs);
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) break;
    pollfd p{s, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) break;
    const ssize_t n = ::recv(s, buf, sizeof buf, 0);
    if (n <= 0) break;
    response.append(buf, static_cast<std::size_t>(n));
  }
  ::close(s);
  if (response.rfind("HTTP/", 0) != 0) return r;
  const auto sp = response.find(' ');
  r.status = std::atoi(response.c_str() + sp + 1);
  const auto bodyAt = response.find("\r\n\r\n");
  if (bodyAt != std::string::npos) r.body = response.substr(bodyAt + 4);
  return r;
}

std::string urlEncode(const std::string& s) {
  std::string out;
  for (unsigned char c : s) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') {
      out += static_cast<char>(c);
    } else {
      char tmp[4];
      std::snprintf(tmp, sizeof tmp, "%%%02X", c);
      out += tmp;
    }
  }
  return out;
}

bool waitFor(const std::function<bool()>& condition, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return condition();
}

ChildProcess::ChildProcess(const std::vector<std::string>& argv, const std::string& stdoutPath,
                           const std::string& stderrPath) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, stdoutPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  posix_spawn_file_actions_addopen(&actions, 2, stderrPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw std::runtime_error("posix_spawn " + argv[0] + ": " + std::strerror(rc));
  pid_ = pid;
}

ChildProcess::~ChildProcess() {
  if (pid_ < 0) return;
  signal(SIGTERM);
  if (!wait(std::chrono::milliseconds(5000))) {
    signal(SIGKILL);
    wait(std::chrono::milliseconds(5000));
  }
}

bool ChildProcess::running() {
  if (pid_ < 0) return false;
  return !wait(std::chrono::milliseconds(0)).has_value();
}

std::optional<int> ChildProcess::wait(std::chrono::milliseconds timeout) {
  if (pid_ < 0) return status_;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    int st = 0;
    const pid_t r = ::waitpid(pid_, &st, WNOHANG);
    if (r == pid_) {
      status_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      pid_ = -1;
      return status_;
    }
    if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

void ChildProcess::signal(int sig) {
  if (pid_ > 0) ::kill(pid_, sig);
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::uint8_t> readBytes(const std::string& path) {
  const std::string s = readFile(path);
  return std::vector<std::uint8_t>(s.begin(), s.end());
}

void writeBytes(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
}

std::vector<std::vector<std::uint8_t>> makeStream(int seconds, std::int64_t t0) {
  std::vector<std::vector<std::uint8_t>> out;
  constexpr int n = 25;
  std::vector<std::uint16_t> x(n), y(n), z(n);
  out.push_back(telemetry::encodeAttitudePacket(0x103, 0, t0, 1, 120.0, -60.0));
  for (int s = 0; s < seconds; ++s) {
    for (int k = 0; k < n; ++k) {
      x[k] = static_cast<std::uint16_t>(30000 + 50 * k + s);
      y[k] = static_cast<std::uint16_t>(32000 - 20 * k);
      z[k] = static_cast<std::uint16_t>(33000 + (k * s) % 97);
    }
    telemetry::ScienceHeader h;
    h.apid = 0x101;
    h.sequenceCount = static_cast<std::uint16_t>(s);
    h.t0 = t0 + static_cast<std::int64_t>(s) * 1'000'000'000LL;
    out.push_back(telemetry::encodeSciencePacket(h, {x, y, z}));
    if (s % 4 == 0)
      out.push_back(telemetry::encodeSunPulsePacket(0x102, static_cast<std::uint16_t>(s / 4),
                                                    h.t0 + 300'000'000, 1, 4'000'000));
  }
  return out;
}

std::vector<std::uint8_t> concatenate(const std::vector<std::vector<std::uint8_t>>& packets) {
  std::vector<std::uint8_t> out;
  for (const auto& p : packets) out.insert(out.end(), p.begin(), p.end());
  return out;
}

}  // namespace staff::transport::test
