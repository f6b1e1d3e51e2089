// Where `staff sim` puts its packets: a raw packet file (in `staff`), or live to a daemon at a
// pace (in staff-net, which links ZeroMQ: SimLive.cpp).
#pragma once

#include <memory>
#include <string>

#include "simulation/StreamSimulator.hpp"

namespace staff::cli {

class SimPacketOutput {
 public:
  virtual ~SimPacketOutput() = default;
  // Takes one packet in emission order; false: stop (a stop signal arrived while waiting).
  virtual bool put(const simulation::SimPacket& packet) = 0;
  // At the end: false when something could not be written.
  virtual bool finish() = 0;
};

struct SimLiveOptions {
  std::string endpoint;   // --to
  bool bind = false;      // --bind: bind instead of connect
  double speed = 1.0;     // --speed: times real time; infinity: as fast as the receiver takes
  double lingerS = 10.0;  // --linger
};

// Makes the live output; throws std::runtime_error when the socket cannot connect or bind.
using SimLiveOutputFactory = std::unique_ptr<SimPacketOutput> (*)(const SimLiveOptions&);

}  // namespace staff::cli
