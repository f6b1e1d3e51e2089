// staff-net's half of `staff sim --to`: the packets PUSHed to a daemon at the scenario's pace.
#include <zmq.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <thread>

#include "common/SignalStop.hpp"
#include "journal/ReplayPacer.hpp"
#include "staff/Commands.hpp"
#include "staff/PushSocket.hpp"
#include "staff/SimOutput.hpp"

namespace staff::cli {
namespace {

class LiveOutput final : public SimPacketOutput {
 public:
  explicit LiveOutput(const SimLiveOptions& o) : pacer_(o.speed) {
    const int linger = static_cast<int>(std::llround(o.lingerS * 1000.0));
    zmq_setsockopt(push_.socket, ZMQ_LINGER, &linger, sizeof linger);
    const int rc = o.bind ? zmq_bind(push_.socket, o.endpoint.c_str())
                          : zmq_connect(push_.socket, o.endpoint.c_str());
    if (rc != 0)
      throw std::runtime_error(std::string("cannot ") + (o.bind ? "bind " : "connect ") +
                               o.endpoint + ": " + zmq_strerror(zmq_errno()));
  }

  bool put(const simulation::SimPacket& p) override {
    using Clock = std::chrono::steady_clock;
    if (pacer_.paced()) {
      const auto due = pacer_.due(p.emitTime, Clock::now());
      while (!stopRequested() && Clock::now() < due)
        std::this_thread::sleep_for(
            std::min<Clock::duration>(due - Clock::now(), std::chrono::milliseconds(100)));
      if (stopRequested()) return false;
    }
    return sendPacket(push_.socket, p.bytes);
  }
  bool finish() override { return true; }  // the socket's linger waits at destruction

 private:
  PushSocket push_;
  transport::ReplayPacer pacer_;
};

std::unique_ptr<SimPacketOutput> makeLiveOutput(const SimLiveOptions& o) {
  return std::make_unique<LiveOutput>(o);
}

}  // namespace

int simLiveCommand(int argc, char** argv) {
  return simCommand(argc, argv, makeLiveOutput);
}

}  // namespace staff::cli
