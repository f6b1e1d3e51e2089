// A ZeroMQ PUSH socket with its own context, and a send that waits for room (back-pressure) but
// not past a stop request: shared by `staff replay` and `staff sim --to`.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>
#include <zmq.hpp>

#include "common/SignalStop.hpp"

namespace staff::cli {

// cppzmq owns both: the socket closes first, then the context terminates, which waits up to the
// socket's linger for packets still queued. `socket` is the handle for the C API calls.
struct PushSocket {
  zmq::context_t context;
  zmq::socket_t owned{context, zmq::socket_type::push};
  void* const socket = owned.handle();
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
