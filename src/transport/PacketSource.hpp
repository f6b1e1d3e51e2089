// The input side of the daemon: something that yields one raw CCSDS packet at a time.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace staff::transport {

// A source of raw packets (live ZeroMQ input or a paced file replay). Implementations say in their
// own comment which methods are thread-safe; every one of them allows stop() from another thread.
class PacketSource {
 public:
  virtual ~PacketSource() = default;

  // Waits up to `timeoutMs` (negative: without limit) for the next packet and copies it into
  // `packet` (reusing its capacity). False on timeout, after stop() and at the end of the input;
  // done() tells the last two from a timeout.
  virtual bool next(std::vector<std::uint8_t>& packet, int timeoutMs) = 0;
  // The same without a copy where the source can avoid one: `packet` views the source's own
  // buffer until the next call. Unlike next(), a source may yield an empty packet here (a live
  // message whose last frame is empty: ICD 8 makes it a `length` rejection, which the daemon
  // counts).
  virtual bool nextView(std::span<const std::uint8_t>& packet, int timeoutMs) {
    if (!next(viewBuffer_, timeoutMs)) return false;
    packet = viewBuffer_;
    return true;
  }
  // Makes a waiting or later next() return false at once. Safe from any thread and from a signal
  // handler.
  virtual void stop() = 0;
  // True once no packet will come any more: stopped, or (files) read to the end.
  virtual bool done() const = 0;

 private:
  std::vector<std::uint8_t> viewBuffer_;  // nextView()'s copy for sources that only copy
};

}  // namespace staff::transport
