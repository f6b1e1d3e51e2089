// Test clients of a staffd process: a SUB collecting every message (optionally with CURVE), a PUSH
// sender (optionally with CURVE), and the CSV and header helpers every daemon and reliability test
// shares.
#pragma once

#include <gtest/gtest.h>
#include <zmq.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "staff/v1/messages.pb.h"

namespace staff::test {

// CURVE client keys (Z85); empty publicKey: a plain (NULL mechanism) client.
struct ClientCurve {
  std::string publicKey, secretKey, serverKey;
};

inline void applyCurve(void* s, const ClientCurve& k) {
  if (k.publicKey.empty()) return;
  zmq_setsockopt(s, ZMQ_CURVE_SERVERKEY, k.serverKey.c_str(), 41);
  zmq_setsockopt(s, ZMQ_CURVE_PUBLICKEY, k.publicKey.c_str(), 41);
  zmq_setsockopt(s, ZMQ_CURVE_SECRETKEY, k.secretKey.c_str(), 41);
}

// Every [topic][payload] message, in arrival order, across daemon restarts (SUB reconnects).
class CollectingSub {
 public:
  explicit CollectingSub(const std::string& endpoint, const ClientCurve& curve = {})
      : ctx_(zmq_ctx_new()), sock_(zmq_socket(ctx_, ZMQ_SUB)) {
    const int hwm = 0;
    zmq_setsockopt(sock_, ZMQ_RCVHWM, &hwm, sizeof hwm);
    applyCurve(sock_, curve);
    zmq_setsockopt(sock_, ZMQ_SUBSCRIBE, "", 0);
    zmq_connect(sock_, endpoint.c_str());
    thread_ = std::thread([this] { loop(); });
  }
  ~CollectingSub() {
    stop();
    zmq_close(sock_);
    zmq_ctx_term(ctx_);
  }
  void stop() {
    running_ = false;
    if (thread_.joinable()) thread_.join();
  }
  std::size_t count(const std::string& topic) {
    std::lock_guard lock(mu_);
    return byTopic_[topic].size();
  }
  std::size_t total() {
    std::lock_guard lock(mu_);
    std::size_t n = 0;
    for (const auto& [t, v] : byTopic_) n += v.size();
    return n;
  }
  std::vector<std::string> payloads(const std::string& topic) {
    std::lock_guard lock(mu_);
    return byTopic_[topic];
  }
  std::map<std::string, std::vector<std::string>> all() {
    std::lock_guard lock(mu_);
    return byTopic_;
  }

 private:
  void loop() {
    while (running_) {
      zmq_pollitem_t item{sock_, 0, ZMQ_POLLIN, 0};
      if (zmq_poll(&item, 1, 50) <= 0) continue;
      zmq_msg_t topic, body;
      zmq_msg_init(&topic);
      zmq_msg_init(&body);
      zmq_msg_recv(&topic, sock_, 0);
      zmq_msg_recv(&body, sock_, 0);
      std::lock_guard lock(mu_);
      byTopic_[std::string(static_cast<char*>(zmq_msg_data(&topic)), zmq_msg_size(&topic))]
          .emplace_back(static_cast<char*>(zmq_msg_data(&body)), zmq_msg_size(&body));
      zmq_msg_close(&topic);
      zmq_msg_close(&body);
    }
  }
  void* ctx_;
  void* sock_;
  std::thread thread_;
  std::atomic<bool> running_{true};
  std::mutex mu_;
  std::map<std::string, std::vector<std::string>> byTopic_;
};

class PushClient {
 public:
  explicit PushClient(const std::string& endpoint, const ClientCurve& curve = {})
      : ctx_(zmq_ctx_new()), sock_(zmq_socket(ctx_, ZMQ_PUSH)) {
    applyCurve(sock_, curve);
    zmq_connect(sock_, endpoint.c_str());
  }
  ~PushClient() {
    const int linger = 2000;
    zmq_setsockopt(sock_, ZMQ_LINGER, &linger, sizeof linger);
    zmq_close(sock_);
    zmq_ctx_term(ctx_);
  }
  void send(const std::vector<std::uint8_t>& p) { zmq_send(sock_, p.data(), p.size(), 0); }
  // Without blocking (a client whose handshake was refused never gets a peer).
  void trySend(const std::vector<std::uint8_t>& p) {
    zmq_send(sock_, p.data(), p.size(), ZMQ_DONTWAIT);
  }

 private:
  void* ctx_;
  void* sock_;
};

struct CsvRow {
  std::int64_t t;
  double b[3];
  std::uint32_t q;
};

inline std::vector<CsvRow> readCalibrateCsv(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::vector<CsvRow> rows;
  while (std::getline(in, line)) {
    CsvRow r{};
    std::stringstream ss(line);
    std::string f;
    std::getline(ss, f, ',');
    r.t = std::stoll(f);
    for (double& b : r.b) {
      std::getline(ss, f, ',');
      b = f == "nan" ? std::nan("") : std::stod(f);
    }
    std::getline(ss, f, ',');
    r.q = static_cast<std::uint32_t>(std::stoul(f));
    rows.push_back(r);
  }
  return rows;
}

inline v1::Header headerOf(const std::string& topic, const std::string& payload) {
  auto parse = [&](auto msg) {
    EXPECT_TRUE(msg.ParseFromString(payload)) << topic;
    return msg.header();
  };
  if (topic.ends_with(".wf.sr2") || topic.ends_with(".wf.gse")) return parse(v1::WaveformBlock{});
  if (topic.ends_with(".dc.sr2")) return parse(v1::DcField{});
  if (topic.ends_with(".spectra.sr2")) return parse(v1::Spectrum{});
  if (topic.ends_with(".event")) return parse(v1::Event{});
  return parse(v1::Status{});
}

// Every payload parsed as M.
template <class M>
std::vector<M> parseAll(const std::vector<std::string>& payloads) {
  std::vector<M> out;
  for (const auto& p : payloads) {
    M m;
    EXPECT_TRUE(m.ParseFromString(p));
    out.push_back(std::move(m));
  }
  return out;
}

// Samples in science packets (ICD: kind octet 12 == 1, count at 17..18), as Staffd_test counts
// them.
inline std::uint64_t scienceSamples(const std::vector<std::uint8_t>& p) {
  return p.size() > 18 && p[12] == 0x01 ? static_cast<std::uint64_t>((p[17] << 8) | p[18]) : 0;
}

}  // namespace staff::test
