// Eventfd wrapper.
#include "ops/EventFd.hpp"

#include <poll.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <system_error>

namespace staff::transport {

EventFd::EventFd() : fd_(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)) {
  if (fd_ < 0) throw std::system_error(errno, std::generic_category(), "eventfd");
}

EventFd::~EventFd() {
  ::close(fd_);
}

void EventFd::signal() const {
  const std::uint64_t one = 1;
  // A full counter (EAGAIN) is still a signalled one, so the result can be ignored.
  [[maybe_unused]] const auto n = ::write(fd_, &one, sizeof one);
}

bool EventFd::drain() const {
  std::uint64_t value = 0;
  return ::read(fd_, &value, sizeof value) == static_cast<ssize_t>(sizeof value) && value != 0;
}

bool EventFd::isSignalled() const {
  pollfd p{fd_, POLLIN, 0};
  return ::poll(&p, 1, 0) == 1 && (p.revents & POLLIN) != 0;
}

}  // namespace staff::transport
