// A ZeroMQ PUSH socket with its own context, and a send that waits for room (back-pressure) but
// not past a stop request: shared by `staff replay` and `staff sim --to`.
#pragma once

#include <zmq.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/SignalStop.hpp"

namespace staff::cli {

struct PushSocket {
  void* ctx = zmq_ctx_new();
  void* socket = zmq_socket(ctx, ZMQ_PUSH);
  PushSocket() = default;
  PushSocket(const PushSocket&) = delete;
  PushSocket& operator=(const PushSocket&) = delete;
  ~PushSocket() {
    zmq_close(socket);
    zmq_ctx_term(ctx);  // waits up to the linger for packets still queued
  }
};

// Sends one packet, waiting for room but not past a stop request; false when stopped.
inline bool sendPacket(void* socket, const std::vector<std::uint8_t>& packet) {
  for (;;) {
    if (zmq_send(socket, packet.data(), packet.size(), ZMQ_DONTWAIT) >= 0) return true;
    if (zmq_errno() != EAGAIN && zmq_errno() != EINTR)
      throw std::runtime_error(std::string("zmq_send: ") + zmq_strerror(zmq_errno()));
    if (stopRequested()) return false;
    zmq_pollitem_t item{socket, 0, ZMQ_POLLOUT, 0};
    zmq_poll(&item, 1, 200);
  }
}

}  // namespace staff::cli
