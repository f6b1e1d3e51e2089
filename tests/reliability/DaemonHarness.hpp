// Helpers of the reliability tests: a subscriber that records every message of every topic (at full
// speed or deliberately slowly), Protobuf header access by topic, a staffd configuration writer and
// the VmRSS of a process.
#pragma once

#include <gtest/gtest.h>
#include <zmq.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "daemon/StaffdClients.hpp"
#include "staff/v1/messages.pb.h"
#include "support/TestSupport.hpp"

namespace staff::reliability {

// The staffd binary under test (STAFFD_BIN: every target that includes this header defines it).
inline constexpr const char* kStaffd = STAFFD_BIN;

struct SubscriberOptions {
  int receiveHighWaterMark = 0;  // ZMQ_RCVHWM; 0 = unlimited (lose nothing here)
  std::chrono::milliseconds perMessageDelay{
      0};              // a slow reader: sleep this long after each message
  std::string prefix;  // subscription prefix ("" = every topic)
};

// A SUB socket collecting [topic][payload] messages in a thread until stopped. Stores the ZeroMQ
// context and socket (used by the thread only) and the messages (guarded by mu_).
class Subscriber {
 public:
  Subscriber(const std::string& endpoint, SubscriberOptions options = {})
      : options_(std::move(options)), ctx_(zmq_ctx_new()), sock_(zmq_socket(ctx_, ZMQ_SUB)) {
    zmq_setsockopt(sock_, ZMQ_RCVHWM, &options_.receiveHighWaterMark,
                   sizeof options_.receiveHighWaterMark);
    zmq_setsockopt(sock_, ZMQ_SUBSCRIBE, options_.prefix.data(), options_.prefix.size());
    zmq_connect(sock_, endpoint.c_str());
    thread_ = std::thread([this] { loop(); });
  }
  ~Subscriber() {
    stop();
    const int linger = 0;
    zmq_setsockopt(sock_, ZMQ_LINGER, &linger, sizeof linger);
    zmq_close(sock_);
    zmq_ctx_term(ctx_);
  }
  Subscriber(const Subscriber&) = delete;
  Subscriber& operator=(const Subscriber&) = delete;

  void stop() {
    running_ = false;
    if (thread_.joinable()) thread_.join();
  }
  std::size_t count(const std::string& topic) {
    std::lock_guard lock(mu_);
    auto it = byTopic_.find(topic);
    return it == byTopic_.end() ? 0 : it->second.size();
  }
  std::size_t total() {
    std::lock_guard lock(mu_);
    return total_;
  }
  // The last payload of `topic` ("" when none yet).
  std::string last(const std::string& topic) {
    std::lock_guard lock(mu_);
    auto it = byTopic_.find(topic);
    return it == byTopic_.end() || it->second.empty() ? std::string() : it->second.back();
  }
  // True once a staff.status with input_done arrived (a replay's last message).
  bool sawFinalStatus() { return finalStatus_.load(); }
  std::map<std::string, std::vector<std::string>> take() {
    stop();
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
      std::string t(static_cast<char*>(zmq_msg_data(&topic)), zmq_msg_size(&topic));
      std::string b(static_cast<char*>(zmq_msg_data(&body)), zmq_msg_size(&body));
      zmq_msg_close(&topic);
      zmq_msg_close(&body);
      if (t == "staff.status") {
        v1::Status s;
        if (s.ParseFromString(b) && s.input_done()) finalStatus_ = true;
      }
      {
        std::lock_guard lock(mu_);
        byTopic_[t].push_back(std::move(b));
        ++total_;
      }
      if (options_.perMessageDelay.count() > 0)
        std::this_thread::sleep_for(options_.perMessageDelay);
    }
  }
  SubscriberOptions options_;
  void* ctx_;
  void* sock_;
  std::thread thread_;
  std::atomic<bool> running_{true};
  std::atomic<bool> finalStatus_{false};
  std::mutex mu_;
  std::map<std::string, std::vector<std::string>> byTopic_;  // payloads in arrival order
  std::size_t total_ = 0;                                    // messages received
};

using test::headerOf;
using test::parseAll;

// A staffd configuration for spacecraft 1 with the shipped tables; `extraOutput` goes into the
// output section (e.g. "send_high_water_mark: 0").
inline std::string writeConfig(const transport::test::TempDir& dir, const std::string& input,
                               const std::string& output, const std::string& extraOutput = "") {
  std::ostringstream c;
  c << "inputs { endpoint: \"" << input << "\" kind: PULL }\n"
    << "transfer_functions { directory: \"" << STAFF_SOURCE_DIR
    << "/config/transfer-functions\" }\n"
    << "calibration { preset: \"caa\" }\n"
    << "spacecraft { id: 1 }\n"
    << "output { endpoint: \"" << output << "\" status_interval_s: 0.2 " << extraOutput << " }\n"
    << "metrics { address: \"127.0.0.1:0\" }\n";
  const std::string path = dir.file("staffd.textproto");
  std::ofstream(path) << c.str();
  return path;
}

// The sum of the samples of metric `name` in a Prometheus text exposition, over the series whose
// line contains `labelFilter` (e.g. "reason=\"crc\"").
inline double scrapeSum(const std::string& body, const std::string& name,
                        const std::string& labelFilter = "") {
  double sum = 0.0;
  std::istringstream lines(body);
  for (std::string l; std::getline(lines, l);) {
    if (l.rfind(name, 0) != 0 ||
        (l.size() > name.size() && l[name.size()] != '{' && l[name.size()] != ' '))
      continue;
    if (!labelFilter.empty() && l.find(labelFilter) == std::string::npos) continue;
    sum += std::stod(l.substr(l.rfind(' ') + 1));
  }
  return sum;
}

// The metrics port staffd logged at start-up ("metrics on port N"), 0 when not found.
inline std::uint16_t loggedMetricsPort(const std::string& log) {
  const auto at = log.find("metrics on port ");
  if (at == std::string::npos) return 0;
  return static_cast<std::uint16_t>(std::stoi(log.substr(at + 16)));
}

// VmRSS of a process in KiB, 0 when it cannot be read.
inline std::uint64_t vmRssKiB(int pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stoull(line.substr(6));
  }
  return 0;
}

}  // namespace staff::reliability
