// Live packet input: a ZeroMQ PULL or SUB socket, one packet per message (ICD 1: a single frame or
// the last frame of a multipart message).
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "config/ZmqSourceConfig.hpp"
#include "net/PacketSource.hpp"

namespace staff::transport {

class Metrics;

// What the source saw. ZeroMQ itself drops an oversize frame (> ZMQ_MAXMSGSIZE) by disconnecting
// the peer, without telling the receiver anything else: such a drop shows up only as a
// disconnect here. A SUB socket's losses happen at the publisher and are not visible here at all
// (the telemetry front end sees them as sequence-count gaps).
struct ZmqSourceStats {
  std::uint64_t messages = 0;           // ZeroMQ messages received
  std::uint64_t packets = 0;            // packets returned by next()
  std::uint64_t multipartMessages = 0;  // messages of more than one frame (packet = last frame)
  std::uint64_t emptyPackets = 0;       // messages whose last frame was empty (next(): dropped;
                                        // nextView(): yielded, for the daemon's `length` count)
  std::uint64_t connections = 0;        // peers accepted or connected (socket monitor)
  std::uint64_t disconnects = 0;        // peers lost, including those cut for an oversize frame
  std::uint64_t handshakeFailures = 0;  // ZMTP handshakes that failed
  std::uint64_t authDenied = 0;  // CURVE: peers the ZAP handler refused (key not allowed, no CURVE)
};

// Stores its own ZeroMQ context, the bound or connected socket, a socket monitor and a stop
// EventFd. next() and nextView() must be called from one thread at a time; stop(), done() and
// stats() from any thread. The socket is closed (linger 0) on destruction. With `metrics`, every
// peer connected and lost is counted (staff_input_connections_total, staff_input_disconnects_total:
// an oversize message shows up there only).
class ZmqPacketSource final : public PacketSource {
 public:
  // Binds or connects; throws on failure. `metrics` (optional, must outlive the source) counts
  // CURVE refusals.
  explicit ZmqPacketSource(const ZmqSourceConfig& config, Metrics* metrics = nullptr);
  ~ZmqPacketSource() override;
  ZmqPacketSource(const ZmqPacketSource&) = delete;
  ZmqPacketSource& operator=(const ZmqPacketSource&) = delete;

  bool next(std::vector<std::uint8_t>& packet, int timeoutMs) override;
  // Views the received ZeroMQ frame itself (no copy); yields empty last frames too.
  bool nextView(std::span<const std::uint8_t>& packet, int timeoutMs) override;
  void stop() override;
  bool done() const override;

  ZmqSourceStats stats() const;
  // The endpoint actually bound or connected (ZMQ_LAST_ENDPOINT: the port chosen for
  // "tcp://...:*").
  const std::string& endpoint() const { return endpoint_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;  // ZeroMQ context, sockets, counters
  std::string endpoint_;        // resolved endpoint
};

}  // namespace staff::transport
