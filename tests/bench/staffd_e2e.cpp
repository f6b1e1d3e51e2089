// End-to-end benchmark of a real staffd process (docs/performance.md, deploy/bench.sh): raw packets
// pushed over ZeroMQ (ipc or tcp loopback) into its PULL input, every topic subscribed by this
// process (a SUB socket on its own thread), vector samples per second in and out, the daemon's own
// staff_processing_latency_seconds histogram scraped from /metrics, and staffd's peak RSS (VmHWM).
//
// usage: staff_bench_e2e --staffd PATH --config CFG --mode push|pace|replay [options] FILE.dwp...
//   --mode push       push every packet as fast as the PULL socket takes it (live mode)
//   --mode pace       push at the packets' own pace times --speed (live mode), for the latency
//   --mode replay     run `staffd --replay MERGED --speed max` (mode REPLAY), for peak RSS
//   --transport ipc|tcp   input and output endpoints (default ipc)
//   --speed X         pace mode: X times real time (default 1)
//   --seconds S       pace mode: only the first S seconds of the stream (default: all)
//   --merged FILE     where the time-merged stream is written for --mode replay
// The files (one per spacecraft, e.g. from `staff sim`) are merged in time order, each file's own
// packet order kept. One line of key=value results goes to stdout.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "journal/FileReplaySource.hpp"
#include "staff/v1/messages.pb.h"
#include "telemetry/ApidMap.hpp"
#include "telemetry/PacketDecoder.hpp"
#include "telemetry/RawFileReader.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

double secondsSince(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

struct Stream {
  std::vector<std::vector<std::uint8_t>> packets;  // merged, time order
  std::vector<staff::core::Tt2000Ns> times;        // pacing time of each packet
  std::uint64_t scienceSamples = 0;                // vector samples in the science packets
  int spacecraft = 0;                              // distinct spacecraft with science
};

Stream loadMerged(const std::vector<std::string>& files) {
  struct One {
    std::vector<std::vector<std::uint8_t>> p;
    std::vector<staff::core::Tt2000Ns> t;
    std::size_t next = 0;
  };
  std::vector<One> all;
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    if (!in) throw std::runtime_error("cannot open " + f);
    staff::telemetry::RawFileReader r(in);
    std::span<const std::uint8_t> p;
    std::uint64_t off = 0;
    One one;
    staff::core::Tt2000Ns last = 0;
    while (r.next(p, off)) {
      if (auto t = staff::transport::trustedPacketTime(p)) last = *t;
      one.p.emplace_back(p.begin(), p.end());
      one.t.push_back(last);
    }
    all.push_back(std::move(one));
  }
  Stream s;
  staff::telemetry::PacketDecoder dec(staff::telemetry::ApidMap::defaults());
  std::map<int, bool> seen;
  for (;;) {  // k-way merge by the head packet's time: each file keeps its own (emission) order
    One* best = nullptr;
    for (auto& o : all)
      if (o.next < o.p.size() && (!best || o.t[o.next] < best->t[best->next])) best = &o;
    if (!best) break;
    auto& p = best->p[best->next];
    const auto st = dec.decode(p);
    if (st.ok && st.kind == staff::telemetry::PacketKind::kScience) {
      s.scienceSamples += dec.science().n;
      seen[dec.science().spacecraft] = true;
    }
    s.times.push_back(best->t[best->next]);
    s.packets.push_back(std::move(p));
    ++best->next;
  }
  s.spacecraft = static_cast<int>(seen.size());
  return s;
}

int freeTcpPort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) throw std::runtime_error("bind");
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(fd);
  return ntohs(a.sin_port);
}

std::optional<std::string> httpGet(int port, const std::string& path) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return std::nullopt;
  }
  const std::string req = "GET " + path + " HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n";
  if (::write(fd, req.data(), req.size()) < 0) {
    ::close(fd);
    return std::nullopt;
  }
  std::string resp;
  char buf[65536];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n <= 0) break;
    resp.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  if (resp.rfind("HTTP/1.", 0) != 0 || resp.find(" 200 ") == std::string::npos) return std::nullopt;
  const auto body = resp.find("\r\n\r\n");
  return body == std::string::npos ? std::string() : resp.substr(body + 4);
}

// Sum of every sample of a metric whose line starts with `name` (labels matched by `labelPart`).
double metricSum(const std::string& text, const std::string& name,
                 const std::string& labelPart = "") {
  std::istringstream in(text);
  std::string line;
  double sum = 0.0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.rfind(name, 0) != 0) continue;
    const char next = line.size() > name.size() ? line[name.size()] : ' ';
    if (next != '{' && next != ' ') continue;
    if (!labelPart.empty() && line.find(labelPart) == std::string::npos) continue;
    sum += std::stod(line.substr(line.rfind(' ') + 1));
  }
  return sum;
}

struct Histogram {
  std::vector<std::pair<double, double>> buckets;  // (le, cumulative count), +Inf last
  double count = 0.0, sum = 0.0;
  // Prometheus histogram_quantile: linear within the bucket that holds the rank.
  double quantile(double q) const {
    if (count <= 0.0) return std::nan("");
    const double rank = q * count;
    double prevLe = 0.0, prevC = 0.0;
    for (const auto& [le, c] : buckets) {
      if (c >= rank) {
        if (std::isinf(le)) return prevLe;
        return prevLe + (le - prevLe) * (c - prevC > 0 ? (rank - prevC) / (c - prevC) : 0.0);
      }
      prevLe = le;
      prevC = c;
    }
    return prevLe;
  }
};

Histogram latencyHistogram(const std::string& text) {
  Histogram h;
  std::istringstream in(text);
  std::string line;
  const std::string b = "staff_processing_latency_seconds_bucket{";
  while (std::getline(in, line)) {
    if (line.rfind(b, 0) == 0) {
      const auto le = line.find("le=\"");
      const auto q = line.find('"', le + 4);
      const std::string les = line.substr(le + 4, q - le - 4);
      const double lev = les == "+Inf" ? INFINITY : std::stod(les);
      h.buckets.emplace_back(lev, std::stod(line.substr(line.rfind(' ') + 1)));
    }
  }
  h.count = metricSum(text, "staff_processing_latency_seconds_count");
  h.sum = metricSum(text, "staff_processing_latency_seconds_sum");
  std::sort(h.buckets.begin(), h.buckets.end());
  return h;
}

long vmHwmKiB(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stol(line.substr(6));
  return -1;
}

// Counts what the daemon publishes, per kind of topic.
struct Subscriber {
  zmq::context_t& ctx;
  std::string endpoint;
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> sr2Samples{0}, gseMessages{0}, messages{0}, bytes{0};
  std::atomic<std::int64_t> firstWaveformNs{0};  // steady clock of the first waveform message
  std::atomic<std::int64_t> lastWaveformNs{0};   // steady clock of the last waveform message
  std::atomic<bool> gotFirst{false};
  std::thread thread;

  Subscriber(zmq::context_t& c, std::string ep) : ctx(c), endpoint(std::move(ep)) {
    thread = std::thread([this] { loop(); });
  }
  ~Subscriber() {
    stop = true;
    if (thread.joinable()) thread.join();
  }
  void loop() {
    zmq::socket_t sub(ctx, zmq::socket_type::sub);
    sub.set(zmq::sockopt::rcvhwm, 0);
    sub.set(zmq::sockopt::subscribe, "");
    sub.connect(endpoint);
    zmq::message_t topic, payload;
    staff::v1::WaveformBlock wf;
    while (!stop.load()) {
      zmq::pollitem_t item{sub.handle(), 0, ZMQ_POLLIN, 0};
      if (zmq::poll(&item, 1, 50ms) <= 0) continue;
      while (sub.recv(topic, zmq::recv_flags::dontwait)) {
        (void)sub.recv(payload);
        gotFirst = true;
        messages.fetch_add(1);
        bytes.fetch_add(payload.size());
        const std::string_view t(static_cast<const char*>(topic.data()), topic.size());
        const bool isSr2 = t.ends_with(".wf.sr2"), isGse = t.ends_with(".wf.gse");
        if (isSr2 || isGse) {
          // SR2 blocks are parsed to count samples; GSE blocks (the same samples) only counted, to
          // keep this subscriber light on a busy machine.
          if (isGse) {
            gseMessages.fetch_add(1);
          } else if (wf.ParseFromArray(payload.data(), static_cast<int>(payload.size()))) {
            sr2Samples.fetch_add(static_cast<std::uint64_t>(wf.bx_nt_size()));
          }
          lastWaveformNs = Clock::now().time_since_epoch().count();
          if (firstWaveformNs.load() == 0) firstWaveformNs = lastWaveformNs.load();
        }
      }
    }
  }
};

struct Child {
  pid_t pid = -1;
  std::atomic<long> hwmKiB{0};
  std::atomic<bool> done{false};
  std::thread poller;
  int status = 0;
  rusage usage{};

  Child(const std::vector<std::string>& argv, const std::string& log) {
    pid = ::fork();
    if (pid == 0) {
      FILE* f = std::fopen(log.c_str(), "w");
      if (f) {
        ::dup2(fileno(f), 1);
        ::dup2(fileno(f), 2);
      }
      std::vector<char*> a;
      for (const auto& s : argv) a.push_back(const_cast<char*>(s.c_str()));
      a.push_back(nullptr);
      ::execv(a[0], a.data());
      std::perror("execv");
      ::_exit(127);
    }
    poller = std::thread([this] {
      while (!done.load()) {
        const long v = vmHwmKiB(pid);
        if (v > 0) hwmKiB = std::max(hwmKiB.load(), v);
        std::this_thread::sleep_for(20ms);
      }
    });
  }
  bool alive() const { return !done.load(); }
  int wait() {  // idempotent
    if (!done.load()) {
      ::wait4(pid, &status, 0, &usage);
      done = true;
    }
    if (poller.joinable()) poller.join();
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  // Non-blocking: true when the child has exited.
  bool poll() {
    if (done.load()) return true;
    const pid_t r = ::wait4(pid, &status, WNOHANG, &usage);
    if (r == pid) {
      done = true;
      if (poller.joinable()) poller.join();
      return true;
    }
    return false;
  }
  ~Child() {
    if (!done.load()) {
      ::kill(pid, SIGKILL);
      wait();
    }
  }
};

}  // namespace

int main(int argc, char** argv) {
  std::string staffd, config, mode = "push", transport = "ipc", merged;
  double speed = 1.0, seconds = 0.0;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto val = [&]() -> std::string {
      if (i + 1 >= argc) throw std::runtime_error(a + " needs a value");
      return argv[++i];
    };
    if (a == "--staffd")
      staffd = val();
    else if (a == "--config")
      config = val();
    else if (a == "--mode")
      mode = val();
    else if (a == "--transport")
      transport = val();
    else if (a == "--speed")
      speed = std::stod(val());
    else if (a == "--seconds")
      seconds = std::stod(val());
    else if (a == "--merged")
      merged = val();
    else if (a.rfind("--", 0) == 0) {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    } else {
      files.push_back(a);
    }
  }
  if (staffd.empty() || config.empty() || files.empty()) {
    std::fprintf(stderr,
                 "usage: staff_bench_e2e --staffd PATH --config CFG --mode push|pace|replay "
                 "[--transport ipc|tcp] [--speed X] [--seconds S] [--merged FILE] FILE.dwp...\n");
    return 2;
  }
  Stream s = loadMerged(files);
  if (seconds > 0 && !s.times.empty()) {
    const auto end = s.times.front() + static_cast<staff::core::Tt2000Ns>(seconds * 1e9);
    std::size_t n = 0;
    while (n < s.times.size() && s.times[n] < end) ++n;
    s.packets.resize(n);
    s.times.resize(n);
    staff::telemetry::PacketDecoder dec(staff::telemetry::ApidMap::defaults());
    s.scienceSamples = 0;
    for (const auto& p : s.packets) {
      const auto st = dec.decode(p);
      if (st.ok && st.kind == staff::telemetry::PacketKind::kScience)
        s.scienceSamples += dec.science().n;
    }
  }

  const auto dir =
      std::filesystem::temp_directory_path() / ("staff-e2e-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::string in, out;
  if (transport == "tcp") {
    in = "tcp://127.0.0.1:" + std::to_string(freeTcpPort());
    out = "tcp://127.0.0.1:" + std::to_string(freeTcpPort());
  } else {
    in = "ipc://" + (dir / "in.ipc").string();
    out = "ipc://" + (dir / "out.ipc").string();
  }
  const int metricsPort = freeTcpPort();
  const std::string log = (dir / "staffd.log").string();

  std::vector<std::string> args{staffd,
                                "--config",
                                config,
                                "--output",
                                out,
                                "--metrics",
                                "127.0.0.1:" + std::to_string(metricsPort)};
  if (mode == "replay") {
    if (merged.empty()) merged = (dir / "merged.dwp").string();
    std::ofstream f(merged, std::ios::binary);
    for (const auto& p : s.packets)
      f.write(reinterpret_cast<const char*>(p.data()), static_cast<std::streamsize>(p.size()));
    f.close();
    args.insert(args.end(), {"--replay", merged, "--speed", "max"});
  } else {
    args.insert(args.end(), {"--input", in});
  }

  zmq::context_t ctx;
  const auto tStart = Clock::now();
  Child d(args, log);
  Subscriber sub(ctx, out);
  std::string lastMetrics;
  Clock::time_point t0, t1;
  std::uint64_t sr2BeforeStop = 0;
  double outSeconds = 0.0;
  std::int64_t lastBeforeStopNs = 0;  // steady clock of the last waveform before SIGTERM
  if (mode == "replay") {
    // The daemon starts replaying at once: the subscriber may miss the first messages.
    t0 = tStart;
    while (!d.poll()) {
      if (auto m = httpGet(metricsPort, "/metrics")) lastMetrics = *m;
      std::this_thread::sleep_for(200ms);
    }
    t1 = Clock::now();
    std::this_thread::sleep_for(500ms);
    sr2BeforeStop = sub.sr2Samples.load();
    outSeconds = secondsSince(t0, t1);
  } else {
    // Ready: /readyz answers 200 and the subscriber has the periodic status message.
    const auto deadline = Clock::now() + 20s;
    while (Clock::now() < deadline && !(httpGet(metricsPort, "/readyz") && sub.gotFirst.load()))
      std::this_thread::sleep_for(50ms);
    if (!sub.gotFirst.load()) {
      std::fprintf(stderr, "staffd not ready (log %s)\n", log.c_str());
      return 1;
    }
    zmq::socket_t push(ctx, zmq::socket_type::push);
    push.set(zmq::sockopt::linger, 10000);
    push.connect(in);
    t0 = Clock::now();
    const auto pt0 = s.times.empty() ? 0 : s.times.front();
    for (std::size_t i = 0; i < s.packets.size(); ++i) {
      if (mode == "pace") {
        const auto due = t0 + std::chrono::nanoseconds(static_cast<std::int64_t>(
                                  static_cast<double>(s.times[i] - pt0) / speed));
        std::this_thread::sleep_until(due);
      }
      push.send(zmq::buffer(s.packets[i]), zmq::send_flags::none);
    }
    t1 = Clock::now();
    // Wait until nothing new has come for 2 s (the kernel's last half window stays pending until
    // SIGTERM flushes it); at most 10 minutes.
    for (;;) {
      std::this_thread::sleep_for(200ms);
      const auto now = Clock::now();
      const auto lastNs = sub.lastWaveformNs.load();
      const auto last = Clock::time_point(Clock::duration(lastNs));
      if ((lastNs != 0 && last > t1 - 1s && now - last > 2s) || now - t1 > 600s) break;
    }
    lastBeforeStopNs = sub.lastWaveformNs.load();
    const auto last = Clock::time_point(Clock::duration(lastBeforeStopNs));
    sr2BeforeStop = sub.sr2Samples.load();
    outSeconds = secondsSince(t0, last);
    if (auto m = httpGet(metricsPort, "/metrics")) lastMetrics = *m;
    ::kill(d.pid, SIGTERM);
    d.wait();
    std::this_thread::sleep_for(1s);
  }
  const int code = d.wait();
  // Steady state: SR2 samples over the span from the first to the last waveform message (without
  // the start-up: configuration, kernel design, FFTW planning, the first kernel's fill).
  if (mode == "replay") lastBeforeStopNs = sub.lastWaveformNs.load();
  const double firstToLast =
      std::chrono::duration<double>(
          std::chrono::nanoseconds(lastBeforeStopNs - sub.firstWaveformNs.load()))
          .count();
  const Histogram h = latencyHistogram(lastMetrics);
  const double decoded = metricSum(lastMetrics, "staff_samples_decoded_total");
  const double pubDropped = metricSum(lastMetrics, "staff_publish_dropped_total");
  std::printf(
      "mode=%s transport=%s spacecraft=%d packets=%zu samples_in=%llu push_s=%.3f in_rate=%.0f "
      "sr2_out=%llu out_s=%.3f out_rate=%.0f steady_out_rate=%.0f sr2_total=%llu gse_messages=%llu "
      "messages=%llu "
      "decoded_metric=%.0f publish_dropped=%.0f lat_count=%.0f lat_mean_ms=%.3f lat_p50_ms=%.3f "
      "lat_p90_ms=%.3f lat_p99_ms=%.3f hwm_kib=%ld maxrss_kib=%ld user_s=%.2f sys_s=%.2f exit=%d\n",
      mode.c_str(), mode == "replay" ? "file" : transport.c_str(), s.spacecraft, s.packets.size(),
      static_cast<unsigned long long>(s.scienceSamples), secondsSince(t0, t1),
      static_cast<double>(s.scienceSamples) / secondsSince(t0, t1),
      static_cast<unsigned long long>(sr2BeforeStop), outSeconds,
      static_cast<double>(sr2BeforeStop) / outSeconds,
      mode == "replay" ? static_cast<double>(sub.sr2Samples.load()) / firstToLast
                       : static_cast<double>(sr2BeforeStop) / firstToLast,
      static_cast<unsigned long long>(sub.sr2Samples.load()),
      static_cast<unsigned long long>(sub.gseMessages.load()),
      static_cast<unsigned long long>(sub.messages.load()), decoded, pubDropped, h.count,
      h.count > 0 ? 1e3 * h.sum / h.count : std::nan(""), 1e3 * h.quantile(0.5),
      1e3 * h.quantile(0.9), 1e3 * h.quantile(0.99), d.hwmKiB.load(), d.usage.ru_maxrss,
      static_cast<double>(d.usage.ru_utime.tv_sec) +
          1e-6 * static_cast<double>(d.usage.ru_utime.tv_usec),
      static_cast<double>(d.usage.ru_stime.tv_sec) +
          1e-6 * static_cast<double>(d.usage.ru_stime.tv_usec),
      code);
  std::error_code ec;
  if (code == 0) std::filesystem::remove_all(dir, ec);
  return code == 0 ? 0 : 1;
}
