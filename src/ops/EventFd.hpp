// A Linux eventfd used to wake a thread blocked in zmq_poll/poll from another thread.
#pragma once

namespace staff::transport {

// Stores one eventfd (a kernel 64-bit counter). signal() may be called from any thread and from a
// signal handler (it is one write(2)); fd() goes into a poll set; drain() resets the counter.
// Thread-safety: signal(), isSignalled() and drain() are safe from any thread.
class EventFd {
 public:
  EventFd();  // throws std::system_error when the kernel refuses an eventfd
  ~EventFd();
  EventFd(const EventFd&) = delete;
  EventFd& operator=(const EventFd&) = delete;

  int fd() const { return fd_; }
  void signal() const;
  // Returns true when the counter was non-zero, and resets it.
  bool drain() const;
  // Non-destructive: true when the counter is non-zero (a poll with zero timeout).
  bool isSignalled() const;

 private:
  int fd_ = -1;  // the eventfd, non-blocking, close-on-exec
};

}  // namespace staff::transport
