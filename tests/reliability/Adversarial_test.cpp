// Adversarial input (issue 19, items 2, 5, 8, 10 and 12) against the real staffd process, loopback
// only: floods of bad-CRC and of valid HBR packets (memory bounded in octets, valid packets still
// flowing, every shed packet counted in Prometheus), idle and trickling HTTP connections (the
// probes still answer), empty and oversized messages (counted), drops by reason and spacecraft in
// Prometheus, and subscriber churn (a bounded number of repeated retained messages).
//
// Each test takes seconds; the long variants of the issue are opt-in: STAFF_FLOOD_SECONDS (default
// 6; the flood lasted 20), STAFF_PROBE_SECONDS (default 8), STAFF_CHURN_SECONDS (default
// 5). STAFF_ADVERSARIAL_STAFFD runs them against another staffd binary (the previous main's, to see
// them fail there; the configurations use only fields that binary knows). Figures are printed with
// [ figures ] for docs/reliability.md, "Adversarial test (issue 19)".
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>
#include <zmq.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <mutex>
#include <numeric>
#include <random>
#include <set>
#include <thread>

#include "reliability/DaemonHarness.hpp"
#include "telemetry/Crc16.hpp"
#include "telemetry/PacketEncoder.hpp"

namespace staff::reliability {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using transport::test::ChildProcess;
using transport::test::TempDir;

constexpr std::uint64_t kBoundKiB = 256 * 1024;  // the documented RSS bound (docs/operations.md)
constexpr std::uint64_t kAbortKiB =
    768 * 1024;  // beyond this the floods stop: the machine is shared

double envSeconds(const char* name, double fallback) {
  const char* v = std::getenv(name);
  return v ? std::atof(v) : fallback;
}

const char* staffdBinary() {
  const char* e = std::getenv("STAFF_ADVERSARIAL_STAFFD");
  return e && *e ? e : kStaffd;
}

double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// A staffd configuration with a TCP PULL input; `spacecraft` empty: the default 1..4.
std::string writeConfig(const TempDir& dir, const std::string& input, const std::string& output,
                        const std::vector<int>& spacecraft, const std::string& extra = "") {
  std::ostringstream c;
  c << "inputs { endpoint: \"" << input << "\" kind: PULL }\n"
    << "transfer_functions { directory: \"" << STAFF_SOURCE_DIR
    << "/config/transfer-functions\" }\n"
    << "calibration { preset: \"caa\" }\n";
  for (int sc : spacecraft) c << "spacecraft { id: " << sc << " }\n";
  c << "output { endpoint: \"" << output << "\" status_interval_s: 0.2 }\n"
    << "metrics { address: \"127.0.0.1:0\" }\n"
    << extra;
  const std::string path = dir.file("staffd.textproto");
  std::ofstream(path) << c.str();
  return path;
}

// A running staffd with its log, metrics port and a status subscriber that keeps no payloads.
class Daemon {
 public:
  Daemon(const TempDir& dir, const std::string& config, const std::string& output)
      : dir_(dir),
        process_({staffdBinary(), "--config", config}, dir.file("staffd.out"),
                 dir.file("staffd.err")),
        ctx_(zmq_ctx_new()),
        sub_(zmq_socket(ctx_, ZMQ_SUB)) {
    const int hwm = 0;
    zmq_setsockopt(sub_, ZMQ_RCVHWM, &hwm, sizeof hwm);
    zmq_setsockopt(sub_, ZMQ_SUBSCRIBE, "", 0);
    zmq_connect(sub_, output.c_str());
    thread_ = std::thread([this] { loop(); });
    EXPECT_TRUE(
        transport::test::waitFor([&] { return statuses_.load() > 0 || !process_.running(); }, 60s));
    port_ = loggedMetricsPort(log());
    EXPECT_NE(port_, 0) << log();
    // Ready: the pipelines are prepared (FFTW plans) and the input threads run.
    EXPECT_TRUE(transport::test::waitFor(
        [&] {
          return transport::test::httpGet(port_, "/readyz", 1000).status == 200 ||
                 !process_.running();
        },
        120s))
        << log();
  }
  ~Daemon() { stopSub(); }
  void stopSub() {
    running_ = false;
    if (thread_.joinable()) thread_.join();
    if (sub_) {
      const int linger = 0;
      zmq_setsockopt(sub_, ZMQ_LINGER, &linger, sizeof linger);
      zmq_close(sub_);
      zmq_ctx_term(ctx_);
      sub_ = nullptr;
    }
  }
  std::string log() const { return transport::test::readFile(dir_.file("staffd.err")); }
  std::uint16_t port() const { return port_; }
  ChildProcess& process() { return process_; }
  std::string metrics(int timeoutMs = 5000) const {
    return transport::test::httpGet(port_, "/metrics", timeoutMs).body;
  }
  double metric(const std::string& name, const std::string& filter = "") const {
    return scrapeSum(metrics(), name, filter);
  }
  v1::Status lastStatus() {
    std::lock_guard lock(mu_);
    v1::Status s;
    s.ParseFromString(lastStatus_);
    return s;
  }
  std::uint64_t messages() const { return messages_.load(); }
  // Repeated sequence numbers (late-joiner re-sends) seen per retained topic.
  std::map<std::string, std::uint64_t> repeats() {
    std::lock_guard lock(mu_);
    return repeats_;
  }

 private:
  void loop() {
    std::map<std::string, std::set<std::uint64_t>> seen;
    while (running_) {
      zmq_pollitem_t item{sub_, 0, ZMQ_POLLIN, 0};
      if (zmq_poll(&item, 1, 50) <= 0) continue;
      for (;;) {
        zmq_msg_t topic, body;
        zmq_msg_init(&topic);
        zmq_msg_init(&body);
        if (zmq_msg_recv(&topic, sub_, ZMQ_DONTWAIT) < 0) {
          zmq_msg_close(&topic);
          zmq_msg_close(&body);
          break;
        }
        zmq_msg_recv(&body, sub_, 0);
        const std::string t(static_cast<char*>(zmq_msg_data(&topic)), zmq_msg_size(&topic));
        ++messages_;
        if (t == "staff.status" || t.ends_with(".dc.sr2")) {
          const std::string b(static_cast<char*>(zmq_msg_data(&body)), zmq_msg_size(&body));
          const std::uint64_t seq = headerOf(t, b).sequence();
          std::lock_guard lock(mu_);
          if (!seen[t].insert(seq).second) ++repeats_[t];
          if (t == "staff.status") {
            lastStatus_ = b;
            ++statuses_;
          }
        }
        zmq_msg_close(&topic);
        zmq_msg_close(&body);
      }
    }
  }

  const TempDir& dir_;
  ChildProcess process_;
  void* ctx_;
  void* sub_;
  std::thread thread_;
  std::atomic<bool> running_{true};
  std::atomic<std::uint64_t> statuses_{0}, messages_{0};
  std::mutex mu_;
  std::string lastStatus_;
  std::map<std::string, std::uint64_t> repeats_;
  std::uint16_t port_ = 0;
};

// VmRSS of a process every 100 ms in a thread.
class RssSampler {
 public:
  explicit RssSampler(int pid) : pid_(pid), thread_([this] { loop(); }) {}
  ~RssSampler() { stop(); }
  void stop() {
    running_ = false;
    if (thread_.joinable()) thread_.join();
  }
  std::uint64_t maxKiB() const { return max_.load(); }
  std::uint64_t lastKiB() const { return last_.load(); }
  bool tooBig() const { return max_.load() > kAbortKiB; }
  void resetMax() { max_ = last_.load(); }

 private:
  void loop() {
    while (running_) {
      const std::uint64_t r = vmRssKiB(pid_);
      if (r > 0) {
        last_ = r;
        if (r > max_) max_ = r;
      }
      std::this_thread::sleep_for(100ms);
    }
  }
  int pid_;
  std::atomic<bool> running_{true};
  std::atomic<std::uint64_t> max_{0}, last_{0};
  std::thread thread_;
};

struct Push {
  explicit Push(const std::string& endpoint) : ctx(zmq_ctx_new()), sock(zmq_socket(ctx, ZMQ_PUSH)) {
    zmq_connect(sock, endpoint.c_str());
  }
  ~Push() {
    const int linger = 0;
    zmq_setsockopt(sock, ZMQ_LINGER, &linger, sizeof linger);
    zmq_close(sock);
    zmq_ctx_term(ctx);
  }
  // Sends unless `stop` turns true while the peer's queue is full.
  bool send(const void* data, std::size_t size, const std::atomic<bool>& stop, int flags = 0) {
    while (!stop.load()) {
      if (zmq_send(sock, data, size, ZMQ_DONTWAIT | flags) >= 0) return true;
      if (zmq_errno() != EAGAIN) return false;
      zmq_pollitem_t item{sock, 0, ZMQ_POLLOUT, 0};
      zmq_poll(&item, 1, 10);
    }
    return false;
  }
  void* ctx;
  void* sock;
};

// The packet's sequence count and time replaced, CRC made good again (header from beginPacket).
void restamp(std::vector<std::uint8_t>& p, std::uint16_t apid, std::uint16_t seq,
             core::Tt2000Ns t) {
  std::vector<std::uint8_t> head;
  telemetry::beginPacket(head, apid, seq, t);
  std::copy(head.begin(), head.begin() + 4, p.begin());
  std::copy(head.begin() + 6, head.begin() + 12, p.begin() + 6);
  const std::size_t body = p.size() - 2;
  const std::uint16_t crc = telemetry::crc16CcittFalse(std::span(p).first(body));
  p[body] = static_cast<std::uint8_t>(crc >> 8);
  p[body + 1] = static_cast<std::uint8_t>(crc);
}

// Item 2, flood 1: 64 KiB messages with a valid header and a bad CRC, as fast as staffd takes them,
// from one connection, while a second connection sends a valid NBR stream at 50 times real time.
TEST(Adversarial, BadCrcFloodKeepsMemoryBoundedAndValidPacketsFlowing) {
  const double floodS = envSeconds("STAFF_FLOOD_SECONDS", 6.0);
  TempDir dir;
  const std::string in = "tcp://127.0.0.1:" + std::to_string(transport::test::freeLoopbackPort());
  const std::string out = dir.ipc("out");
  Daemon d(dir, writeConfig(dir, in, out, {1}), out);
  ASSERT_NE(d.port(), 0);
  RssSampler rss(d.process().pid());
  std::this_thread::sleep_for(500ms);
  const std::uint64_t baselineKiB = rss.lastKiB();

  constexpr double kPaceS = 0.02;  // one stream second every 20 ms
  const int streamSeconds = static_cast<int>((floodS + 4.0) / kPaceS);
  const auto stream = transport::test::makeStream(streamSeconds);
  std::vector<double> sentAt;  // send time of each science packet (s from t0)
  std::mutex sentMu;
  std::atomic<bool> stop{false}, legitDone{false};
  const auto t0 = Clock::now();
  std::thread legit([&] {
    Push push(in);
    int second = 0;
    for (const auto& p : stream) {
      const bool science = p[12] == 0x01;
      std::this_thread::sleep_until(t0 + std::chrono::duration_cast<Clock::duration>(
                                             std::chrono::duration<double>(second * kPaceS)));
      if (!push.send(p.data(), p.size(), stop)) break;
      if (science) {
        std::lock_guard lock(sentMu);
        sentAt.push_back(since(t0));
        ++second;
      }
    }
    legitDone = true;
    while (!stop.load())
      std::this_thread::sleep_for(10ms);  // stay connected (docs/reliability.md, Limits)
  });
  // /metrics every 100 ms: the probe's answer time, and the science packets of SC1 accepted so far.
  std::vector<std::pair<double, double>> accepted;  // (time, count)
  std::vector<double> scrapeS;
  std::thread poller([&] {
    while (!stop.load()) {
      const auto t = Clock::now();
      const auto r = transport::test::httpGet(d.port(), "/metrics", 2000);
      scrapeS.push_back(r.status == 200 ? since(t) : 99.0);
      if (r.status == 200)
        accepted.emplace_back(since(t0), scrapeSum(r.body, "staff_packets_received_total",
                                                   "kind=\"science\",sc=\"1\""));
      std::this_thread::sleep_for(100ms);
    }
  });
  std::atomic<std::uint64_t> floodSent{0};
  std::thread flood([&] {
    std::this_thread::sleep_until(t0 + 2s);
    Push push(in);
    std::vector<std::uint8_t> m(65536);
    std::mt19937 rng(19);
    for (auto& b : m) b = static_cast<std::uint8_t>(rng());
    std::vector<std::uint8_t> head;
    telemetry::beginPacket(head, 0x101, 7, 800'000'000'000'000'000LL);
    std::copy(head.begin(), head.begin() + 12, m.begin());
    m[4] = static_cast<std::uint8_t>((m.size() - 7) >> 8);
    m[5] = static_cast<std::uint8_t>(m.size() - 7);
    const std::uint16_t crc = telemetry::crc16CcittFalse(std::span(m).first(m.size() - 2));
    m[m.size() - 2] = static_cast<std::uint8_t>((crc >> 8) ^ 0x5A);  // wrong on purpose
    m[m.size() - 1] = static_cast<std::uint8_t>(crc);
    const auto end = Clock::now() + std::chrono::duration<double>(floodS);
    std::atomic<bool> never{false};
    while (Clock::now() < end && !rss.tooBig() && push.send(m.data(), m.size(), never)) ++floodSent;
    while (!stop.load()) std::this_thread::sleep_for(10ms);
  });
  // Flood, then the legit stream to its end, then every message counted.
  ASSERT_TRUE(transport::test::waitFor([&] { return legitDone.load() || rss.tooBig(); },
                                       std::chrono::seconds(static_cast<int>(floodS) + 60)));
  const std::uint64_t duringKiB = rss.maxKiB();
  const double science = static_cast<double>(sentAt.size());
  auto counted = [&] {
    const std::string m = d.metrics();
    return scrapeSum(m, "staff_packets_rejected_total", "reason=\"crc\"") +
           scrapeSum(m, "staff_packets_dropped_total");
  };
  EXPECT_TRUE(transport::test::waitFor(
      [&] { return counted() >= static_cast<double>(floodSent.load()); }, 30s))
      << counted() << " of " << floodSent.load();
  EXPECT_TRUE(transport::test::waitFor(
      [&] {
        return d.metric("staff_packets_received_total", "kind=\"science\",sc=\"1\"") >= science;
      },
      30s));
  // Memory after: the queues are empty again; malloc_trim runs at the next status interval.
  std::this_thread::sleep_for(
      std::chrono::duration<double>(envSeconds("STAFF_FLOOD_AFTER_SECONDS", 3.0)));
  const std::uint64_t afterKiB = rss.lastKiB();
  stop = true;
  legit.join();
  poller.join();
  flood.join();
  const std::string m = d.metrics();

  // The delay of each valid packet sent during the flood: send to the first scrape counting it.
  std::vector<double> lags;
  for (std::size_t k = 0; k < sentAt.size(); ++k) {
    if (sentAt[k] < 2.0 || sentAt[k] > 2.0 + floodS) continue;
    const auto it = std::find_if(accepted.begin(), accepted.end(), [&](const auto& a) {
      return a.second >= static_cast<double>(k + 1);
    });
    lags.push_back(it == accepted.end() ? 99.0 : std::max(0.0, it->first - sentAt[k]));
  }
  std::sort(lags.begin(), lags.end());
  std::sort(scrapeS.begin(), scrapeS.end());
  ASSERT_FALSE(lags.empty());
  std::printf(
      "[ figures ] bad-CRC flood %.0f s: %llu messages of 64 KiB sent (%.0f MiB/s); RSS baseline "
      "%llu KiB, "
      "max during %llu KiB, after %llu KiB; valid packets during the flood: %zu, delay median %.2f "
      "s, max %.2f s "
      "(scrape resolution 0.1 s); /metrics answer median %.3f s, max %.3f s; rejected crc %.0f, "
      "dropped "
      "ingest_queue_full %.0f\n",
      floodS, static_cast<unsigned long long>(floodSent.load()),
      static_cast<double>(floodSent.load()) / 16.0 / floodS,
      static_cast<unsigned long long>(baselineKiB), static_cast<unsigned long long>(duringKiB),
      static_cast<unsigned long long>(afterKiB), lags.size(), lags[lags.size() / 2], lags.back(),
      scrapeS[scrapeS.size() / 2], scrapeS.back(),
      scrapeSum(m, "staff_packets_rejected_total", "reason=\"crc\""),
      scrapeSum(m, "staff_packets_dropped_total", "reason=\"ingest_queue_full\""));
  EXPECT_FALSE(rss.tooBig()) << "the flood was stopped: RSS passed " << kAbortKiB << " KiB";
  EXPECT_LE(duringKiB, kBoundKiB);
  EXPECT_LE(afterKiB, kBoundKiB);
  EXPECT_GT(floodSent.load(), 100u);
  // Every flood message is counted: rejected (crc) or dropped before any decoding.
  EXPECT_EQ(scrapeSum(m, "staff_packets_rejected_total", "reason=\"crc\"") +
                scrapeSum(m, "staff_packets_dropped_total"),
            static_cast<double>(floodSent.load()));
  // Every valid packet came through, none late or missing, each within a second of being sent.
  EXPECT_EQ(scrapeSum(m, "staff_packets_received_total", "kind=\"science\",sc=\"1\""), science);
  EXPECT_EQ(scrapeSum(m, "staff_missing_samples_total", "sc=\"1\""), 0.0);
  EXPECT_EQ(scrapeSum(m, "staff_packets_rejected_total", "reason=\"late\""), 0.0);
  EXPECT_LE(lags.back(), 1.0);
  EXPECT_LE(scrapeS.back(), 1.0) << "a /metrics scrape took longer than 1 s during the flood";
}

// Item 2, flood 2: valid HBR packets of n = 4096 for the four spacecraft, as fast as staffd takes
// them. The calibration cannot keep up: packets are shed before decoding, each counted, every
// sample either published or reported missing, and memory stays bounded.
TEST(Adversarial, ValidHbrFloodOfFourSpacecraftStaysBounded) {
  const double floodS = envSeconds("STAFF_FLOOD_SECONDS", 6.0);
  TempDir dir;
  const std::string in = "tcp://127.0.0.1:" + std::to_string(transport::test::freeLoopbackPort());
  const std::string out = dir.ipc("out");
  Daemon d(dir, writeConfig(dir, in, out, {}), out);
  ASSERT_NE(d.port(), 0);
  RssSampler rss(d.process().pid());
  std::this_thread::sleep_for(500ms);
  const std::uint64_t baselineKiB = rss.lastKiB();

  constexpr int kN = 4096;
  constexpr core::Tt2000Ns kT0 = 800'000'000'000'000'000LL;
  const double packetS = kN / 450.0;
  std::array<std::vector<std::uint8_t>, 4> templ;
  for (int sc = 1; sc <= 4; ++sc) {
    std::array<std::vector<std::uint16_t>, 3> x;
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < kN; ++k)
        x[c].push_back(static_cast<std::uint16_t>(32768 + 3000 * std::sin(0.01 * k + c + sc)));
    telemetry::ScienceHeader h;
    h.apid = static_cast<std::uint16_t>(0x100 * sc + 1);
    h.spacecraft = static_cast<std::uint8_t>(sc);
    h.rate = core::BitRate::kHbr;
    h.t0 = kT0;
    templ[sc - 1] = telemetry::encodeSciencePacket(h, {x[0], x[1], x[2]});
  }
  std::atomic<bool> stop{false};
  std::uint64_t sentPerSc = 0;
  {
    Push push(in);
    const auto end = Clock::now() + std::chrono::duration<double>(floodS);
    for (std::uint64_t k = 0; Clock::now() < end && !rss.tooBig(); ++k) {
      bool ok = true;
      for (int sc = 1; sc <= 4 && ok; ++sc) {
        auto& p = templ[sc - 1];
        restamp(
            p, static_cast<std::uint16_t>(0x100 * sc + 1), static_cast<std::uint16_t>(k % 16384),
            kT0 +
                static_cast<core::Tt2000Ns>(std::llround(static_cast<double>(k) * packetS * 1e9)));
        ok = push.send(p.data(), p.size(), stop);
      }
      if (!ok) break;
      sentPerSc = k + 1;
    }
    const std::uint64_t duringKiB = rss.maxKiB();
    // The queues drain; then one packet more per spacecraft, so that a drop at the very end is a
    // gap the tracker reports too (the sender stays connected until everything is counted).
    const auto floodEnd = Clock::now();
    EXPECT_TRUE(
        transport::test::waitFor([&] { return d.metric("staff_queue_bytes") == 0.0; }, 120s))
        << d.metric("staff_queue_bytes");
    const double drainS = since(floodEnd);
    for (int sc = 1; sc <= 4; ++sc) {
      auto& p = templ[sc - 1];
      restamp(p, static_cast<std::uint16_t>(0x100 * sc + 1),
              static_cast<std::uint16_t>(sentPerSc % 16384),
              kT0 + static_cast<core::Tt2000Ns>(
                        std::llround(static_cast<double>(sentPerSc) * packetS * 1e9)));
      push.send(p.data(), p.size(), stop);
    }
    ++sentPerSc;
    const double sent = 4.0 * static_cast<double>(sentPerSc);
    auto counted = [&] {
      const std::string m = d.metrics();
      return scrapeSum(m, "staff_packets_received_total") +
             scrapeSum(m, "staff_packets_rejected_total") +
             scrapeSum(m, "staff_packets_dropped_total");
    };
    EXPECT_TRUE(transport::test::waitFor([&] { return counted() >= sent; }, 60s))
        << counted() << " of " << sent;
    EXPECT_TRUE(
        transport::test::waitFor([&] { return d.metric("staff_queue_bytes") == 0.0; }, 120s));
    std::this_thread::sleep_for(
        std::chrono::duration<double>(envSeconds("STAFF_FLOOD_AFTER_SECONDS", 3.0)));
    const std::uint64_t afterKiB = rss.lastKiB();
    const std::string m = d.metrics();
    // Latency quantiles from the histogram (upper bucket bounds).
    auto quantile = [&](double q) {
      const double total = scrapeSum(m, "staff_processing_latency_seconds_count");
      for (double le : {0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0}) {
        char f[32];
        std::snprintf(f, sizeof f, "le=\"%g\"", le);
        if (scrapeSum(m, "staff_processing_latency_seconds_bucket", f) >= q * total) return le;
      }
      return 99.0;
    };
    std::printf(
        "[ figures ] valid HBR flood %.0f s, 4 spacecraft, n = 4096: %.0f packets sent (%.1f "
        "MiB/s), accepted %.0f, "
        "dropped pipeline_queue_full %.0f, ingest_queue_full %.0f; RSS baseline %llu KiB, max "
        "during %llu KiB, "
        "after %llu KiB; processing latency p50 <= %g s, p99 <= %g s; samples published (sr2) "
        "%.0f; the queues "
        "drained %.1f s after the flood (status interval 0.2 s)\n",
        floodS, sent, sent * static_cast<double>(templ[0].size()) / 1048576.0 / floodS,
        scrapeSum(m, "staff_packets_received_total"),
        scrapeSum(m, "staff_packets_dropped_total", "reason=\"pipeline_queue_full\""),
        scrapeSum(m, "staff_packets_dropped_total", "reason=\"ingest_queue_full\""),
        static_cast<unsigned long long>(baselineKiB), static_cast<unsigned long long>(duringKiB),
        static_cast<unsigned long long>(afterKiB), quantile(0.5), quantile(0.99),
        scrapeSum(m, "staff_samples_published_total", "frame=\"sr2\""), drainS);
    EXPECT_FALSE(rss.tooBig()) << "the flood was stopped: RSS passed " << kAbortKiB << " KiB";
    EXPECT_LE(duringKiB, kBoundKiB);
    EXPECT_LE(afterKiB, kBoundKiB);
    EXPECT_GT(scrapeSum(m, "staff_packets_dropped_total", "reason=\"pipeline_queue_full\""), 0.0)
        << "the flood did not overload the calibration: nothing was tested";
    // Every packet counted; every sample of every spacecraft decoded or reported missing in a gap.
    EXPECT_EQ(scrapeSum(m, "staff_packets_received_total") +
                  scrapeSum(m, "staff_packets_rejected_total") +
                  scrapeSum(m, "staff_packets_dropped_total"),
              sent);
    for (int sc = 1; sc <= 4; ++sc) {
      const std::string f = "sc=\"" + std::to_string(sc) + "\"";
      EXPECT_EQ(scrapeSum(m, "staff_samples_decoded_total", f) +
                    scrapeSum(m, "staff_missing_samples_total", f),
                static_cast<double>(sentPerSc) * kN)
          << "sc " << sc;
    }
    EXPECT_LE(quantile(0.99), 10.0);
    d.process().signal(SIGTERM);
    EXPECT_EQ(d.process().wait(60s), 0) << d.log();
  }
  // Everything decoded was published (sr2), once the pipelines flushed at the stop.
  const v1::Status last = d.lastStatus();
  for (const auto& s : last.spacecraft())
    EXPECT_EQ(s.samples_published(), s.samples_decoded()) << s.spacecraft();
}

// A TCP connection to 127.0.0.1:port (blocking), -1 on failure.
int connectTcp(std::uint16_t port) {
  const int s = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(port);
  if (::connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(s);
    return -1;
  }
  return s;
}

// Item 5: 200 idle connections and 20 that trickle a request one octet every 2 s (each reconnects
// when the server closes it), while /healthz and /metrics are probed every 200 ms.
TEST(Adversarial, ProbesAnswerUnderIdleAndTricklingConnections) {
  const double seconds = envSeconds("STAFF_PROBE_SECONDS", 8.0);
  TempDir dir;
  const std::string in = "tcp://127.0.0.1:" + std::to_string(transport::test::freeLoopbackPort());
  const std::string out = dir.ipc("out");
  Daemon d(dir, writeConfig(dir, in, out, {1}), out);
  ASSERT_NE(d.port(), 0);
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> reconnects{0};
  std::thread attackers([&] {
    struct Conn {
      int fd;
      bool trickle;
      std::size_t at;
      Clock::time_point next;
    };
    const std::string request = "GET /metrics HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
    std::vector<Conn> conns;
    for (int i = 0; i < 220; ++i)
      conns.push_back({connectTcp(d.port()), i >= 200, 0, Clock::now()});
    while (!stop.load()) {
      for (auto& c : conns) {
        char buf[512];
        if (c.fd >= 0 &&
            ::recv(c.fd, buf, sizeof buf, MSG_DONTWAIT) == 0) {  // closed by the server
          ::close(c.fd);
          c.fd = -1;
        }
        if (c.fd < 0) {
          c = {connectTcp(d.port()), c.trickle, 0, Clock::now()};
          ++reconnects;
        }
        if (c.trickle && Clock::now() >= c.next && c.fd >= 0) {
          ::send(c.fd, request.data() + c.at % (request.size() - 4), 1, MSG_NOSIGNAL);
          ++c.at;
          c.next = Clock::now() + 2s;
        }
      }
      std::this_thread::sleep_for(50ms);
    }
    for (auto& c : conns)
      if (c.fd >= 0) ::close(c.fd);
  });
  std::this_thread::sleep_for(500ms);  // the attackers are connected
  std::vector<double> healthS, metricsS;
  int failures = 0;
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  while (Clock::now() < end) {
    for (const char* path : {"/healthz", "/metrics"}) {
      const auto t = Clock::now();
      const auto r = transport::test::httpGet(d.port(), path, 3000);
      const double s = since(t);
      if (r.status != 200) ++failures;
      (std::string(path) == "/healthz" ? healthS : metricsS).push_back(r.status == 200 ? s : 99.0);
    }
    std::this_thread::sleep_for(200ms);
  }
  stop = true;
  attackers.join();
  std::sort(healthS.begin(), healthS.end());
  std::sort(metricsS.begin(), metricsS.end());
  std::printf(
      "[ figures ] probes under 200 idle + 20 trickling connections, %.0f s: /healthz %zu probes, "
      "median "
      "%.4f s, max %.3f s; /metrics %zu probes, median %.4f s, max %.3f s; %d failed; attacker "
      "reconnects after the server closed them: %llu\n",
      seconds, healthS.size(), healthS[healthS.size() / 2], healthS.back(), metricsS.size(),
      metricsS[metricsS.size() / 2], metricsS.back(), failures,
      static_cast<unsigned long long>(reconnects.load()));
  EXPECT_EQ(failures, 0);
  EXPECT_LE(healthS.back(), 1.0);
  EXPECT_LE(metricsS.back(), 1.0);
}

// Item 8: an empty message, a multipart message whose last frame is empty ([valid packet, ""]) and
// a message above max_message_bytes (ZeroMQ cuts the sender) are all counted.
TEST(Adversarial, EmptyMessagesAreLengthRejectionsAndOversizeDisconnectsAreCounted) {
  TempDir dir;
  const std::string in = "tcp://127.0.0.1:" + std::to_string(transport::test::freeLoopbackPort());
  const std::string out = dir.ipc("out");
  Daemon d(dir, writeConfig(dir, in, out, {1}), out);
  ASSERT_NE(d.port(), 0);
  const auto stream = transport::test::makeStream(3);  // attitude, science 0, pulse 0, science 1, 2
  std::atomic<bool> never{false};
  Push push(in);
  ASSERT_TRUE(push.send("", 0, never));                                            // empty
  ASSERT_TRUE(push.send(stream[1].data(), stream[1].size(), never, ZMQ_SNDMORE));  // [valid, ""]
  ASSERT_TRUE(push.send("", 0, never));
  ASSERT_TRUE(push.send("envelope", 8, never, ZMQ_SNDMORE));  // [x, valid]: the packet
  ASSERT_TRUE(push.send(stream[1].data(), stream[1].size(), never));
  ASSERT_TRUE(
      transport::test::waitFor([&] { return d.lastStatus().messages_offered() >= 3; }, 30s));
  const std::vector<std::uint8_t> big(70000, 0x17);
  ASSERT_TRUE(push.send(big.data(), big.size(), never));  // above 65542: cut
  EXPECT_TRUE(transport::test::waitFor(
      [&] { return d.metric("staff_input_disconnects_total") >= 1.0; }, 30s))
      << d.metrics();
  ASSERT_TRUE(
      push.send(stream[3].data(), stream[3].size(), never));  // the sender reconnects by itself
  EXPECT_TRUE(transport::test::waitFor(
      [&] { return d.metric("staff_packets_received_total", "kind=\"science\",sc=\"1\"") >= 2.0; },
      30s));
  const std::string m = d.metrics();
  EXPECT_EQ(scrapeSum(m, "staff_packets_rejected_total", "reason=\"length\""), 2.0) << m;
  EXPECT_EQ(scrapeSum(m, "staff_packets_received_total", "kind=\"science\",sc=\"1\""), 2.0);
  EXPECT_GE(scrapeSum(m, "staff_input_connections_total"), 2.0);
  EXPECT_TRUE(transport::test::waitFor([&] { return d.lastStatus().messages_offered() == 4; }, 5s))
      << d.lastStatus().DebugString();
  EXPECT_EQ(d.lastStatus().rejected_by_reason().at("length"), 2u);
}

// Item 10: valid packets of a spacecraft not in the configuration, and a burst larger than the
// calibration queue, appear in staff_packets_dropped_total by reason and spacecraft, and add up.
TEST(Adversarial, DropsAndIgnoredPacketsAreExportedByReasonAndSpacecraft) {
  TempDir dir;
  const std::string in = "tcp://127.0.0.1:" + std::to_string(transport::test::freeLoopbackPort());
  const std::string out = dir.ipc("out");
  Daemon d(dir, writeConfig(dir, in, out, {1}, "queues { packets_per_spacecraft: 16 }\n"), out);
  ASSERT_NE(d.port(), 0);
  std::atomic<bool> never{false};
  Push push(in);
  // Spacecraft 2 is not configured: its valid packets are ignored, counted.
  for (int k = 0; k < 5; ++k) {
    auto p = telemetry::encodeSunPulsePacket(0x202, static_cast<std::uint16_t>(k),
                                             800'000'000'000'000'000LL + k * 4'000'000'000LL, 2,
                                             4'000'000);
    ASSERT_TRUE(push.send(p.data(), p.size(), never));
  }
  // A burst of 300 HBR packets of n = 4096 for spacecraft 1: far more than 16 queued packets.
  constexpr int kN = 4096, kBurst = 300;
  std::array<std::vector<std::uint16_t>, 3> x;
  for (int c = 0; c < 3; ++c)
    for (int k = 0; k < kN; ++k)
      x[c].push_back(static_cast<std::uint16_t>(32768 + 1000 * std::sin(0.02 * k + c)));
  telemetry::ScienceHeader h;
  h.apid = 0x101;
  h.rate = core::BitRate::kHbr;
  h.t0 = 800'000'000'000'000'000LL;
  auto p = telemetry::encodeSciencePacket(h, {x[0], x[1], x[2]});
  for (int k = 0; k < kBurst; ++k) {
    restamp(p, 0x101, static_cast<std::uint16_t>(k), h.t0 + std::llround(k * kN / 450.0 * 1e9));
    ASSERT_TRUE(push.send(p.data(), p.size(), never));
  }
  auto counted = [&] {
    const std::string m = d.metrics();
    return scrapeSum(m, "staff_packets_received_total", "sc=\"1\"") +
           scrapeSum(m, "staff_packets_dropped_total");
  };
  EXPECT_TRUE(transport::test::waitFor([&] { return counted() >= kBurst + 5; }, 60s)) << counted();
  const std::string m = d.metrics();
  EXPECT_EQ(
      scrapeSum(m, "staff_packets_dropped_total", "reason=\"unconfigured_spacecraft\",sc=\"2\""),
      5.0)
      << m;
  const double queueFull =
      scrapeSum(m, "staff_packets_dropped_total", "reason=\"pipeline_queue_full\",sc=\"1\"");
  EXPECT_GT(queueFull, 0.0) << m;
  EXPECT_EQ(scrapeSum(m, "staff_packets_received_total", "sc=\"1\"") +
                scrapeSum(m, "staff_packets_dropped_total", "sc=\"1\""),
            static_cast<double>(kBurst));
  std::printf(
      "[ figures ] burst of %d HBR packets (n = 4096) into a 16-packet queue: accepted %.0f, "
      "dropped "
      "pipeline_queue_full %.0f, ingest_queue_full %.0f; unconfigured_spacecraft sc 2: %.0f\n",
      kBurst, scrapeSum(m, "staff_packets_received_total", "sc=\"1\""), queueFull,
      scrapeSum(m, "staff_packets_dropped_total", "reason=\"ingest_queue_full\""),
      scrapeSum(m, "staff_packets_dropped_total", "reason=\"unconfigured_spacecraft\""));
}

// Item 12: a subscriber connecting and closing in a loop while a well-behaved one listens. Each
// subscription wants the retained topics re-sent, and a re-send reaches every subscriber of them.
TEST(Adversarial, SubscriberChurnCostsOthersOnlyAFewRepeats) {
  const double seconds = envSeconds("STAFF_CHURN_SECONDS", 5.0);
  TempDir dir;
  const std::string in = "tcp://127.0.0.1:" + std::to_string(transport::test::freeLoopbackPort());
  const std::string out = dir.ipc("out");
  Daemon d(dir, writeConfig(dir, in, out, {1}), out);
  ASSERT_NE(d.port(), 0);
  std::this_thread::sleep_for(500ms);
  const auto before = d.repeats();
  std::uint64_t cycles = 0;
  {
    void* ctx = zmq_ctx_new();
    const auto end = Clock::now() + std::chrono::duration<double>(seconds);
    while (Clock::now() < end) {
      void* s = zmq_socket(ctx, ZMQ_SUB);
      const int linger = 0;
      zmq_setsockopt(s, ZMQ_LINGER, &linger, sizeof linger);
      zmq_setsockopt(s, ZMQ_SUBSCRIBE, "", 0);
      zmq_connect(s, out.c_str());
      zmq_pollitem_t item{s, 0, ZMQ_POLLIN, 0};
      zmq_poll(&item, 1, 5);  // the subscription reaches the daemon; the re-send may arrive
      zmq_close(s);
      ++cycles;
    }
    zmq_ctx_term(ctx);
  }
  std::this_thread::sleep_for(1s);
  const auto after = d.repeats();
  const std::uint64_t statusRepeats =
      (after.count("staff.status") ? after.at("staff.status") : 0) -
      (before.count("staff.status") ? before.at("staff.status") : 0);
  std::printf(
      "[ figures ] subscriber churn %.0f s: %llu connect/subscribe/close cycles; repeated "
      "staff.status seen "
      "by a well-behaved subscriber: %llu (%.1f per second)\n",
      seconds, static_cast<unsigned long long>(cycles),
      static_cast<unsigned long long>(statusRepeats), static_cast<double>(statusRepeats) / seconds);
  EXPECT_GT(cycles, 100u);
  // At most one re-send per 0.5 s interval (docs/topics.md), plus one for the interval in progress.
  EXPECT_LE(static_cast<double>(statusRepeats), seconds / 0.5 + 2.0);
  EXPECT_GE(statusRepeats, 1u) << "no re-send at all: the churn did not subscribe";
}

}  // namespace
}  // namespace staff::reliability
