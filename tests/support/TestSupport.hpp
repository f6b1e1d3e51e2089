// Helpers for the transport tests: unique temp dirs and ipc paths, free loopback ports, a tiny HTTP
// GET client, child processes that are always reaped, and test packet streams.
#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace staff::transport::test {

// A fresh directory under the gtest temp dir, removed with its content on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  // "ipc://<dir>/<name>" (short enough for the 107-octet socket path limit).
  std::string ipc(const std::string& name) const { return "ipc://" + file(name); }

 private:
  std::filesystem::path path_;  // the directory
};

// A TCP port on 127.0.0.1 that was free a moment ago (bound to port 0, read back, closed).
std::uint16_t freeLoopbackPort();

struct HttpResult {
  int status = 0;  // 0: no answer
  std::string body;
};
// GET http://127.0.0.1:port/path (HTTP/1.0, connection closed by the server).
HttpResult httpGet(std::uint16_t port, const std::string& path, int timeoutMs = 5000);
// Percent-encoding of a URL query value.
std::string urlEncode(const std::string& s);

// Polls `condition` every 10 ms until it is true or `timeout` passes.
bool waitFor(const std::function<bool()>& condition, std::chrono::milliseconds timeout);

// A child process with stdout and stderr redirected to files. The destructor sends SIGTERM, then
// SIGKILL after a grace period, and reaps it: no test leaves a process behind.
class ChildProcess {
 public:
  ChildProcess(const std::vector<std::string>& argv, const std::string& stdoutPath,
               const std::string& stderrPath);
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  bool running();
  // Waits for exit; the exit status (128 + signal when killed), or nullopt on timeout.
  std::optional<int> wait(std::chrono::milliseconds timeout);
  void signal(int sig);
  int pid() const { return pid_; }

 private:
  int pid_ = -1;               // the child, -1 once reaped
  std::optional<int> status_;  // exit status once reaped
};

std::string readFile(const std::string& path);
std::vector<std::uint8_t> readBytes(const std::string& path);
void writeBytes(const std::string& path, const std::vector<std::uint8_t>& bytes);

// A well-formed interleaved stream: `seconds` of NBR science packets (25 samples each, one per
// second) with a sun pulse every 4 s and an attitude packet at the start, all of spacecraft 1,
// starting at `t0`. Each packet is one vector of octets.
std::vector<std::vector<std::uint8_t>> makeStream(int seconds,
                                                  std::int64_t t0 = 800'000'000'000'000'000LL);
std::vector<std::uint8_t> concatenate(const std::vector<std::vector<std::uint8_t>>& packets);

}  // namespace staff::transport::test
