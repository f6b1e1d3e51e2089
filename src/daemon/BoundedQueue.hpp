// A bounded multi-producer multi-consumer queue: the hand-over between staffd's threads.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <mutex>
#include <optional>
#include <utility>

namespace staff::transport {

// Stores at most `capacity` items and, when `byteCapacity` is not 0, items whose costs (the octets
// each holds, as the caller counts them) add up to at most `byteCapacity`; an empty queue takes one
// item whatever its cost, so nothing is ever too large to pass. Producers either fail fast
// (tryPush: live ingest never blocks, the caller counts the drop) or wait for room (push: replay
// applies back-pressure instead of dropping); forcePush ignores both bounds (for an item whose
// admission the caller already decided, see hasRoomFor). close() wakes everyone; pop() then drains
// what is left and returns nullopt at the end. peakBytes() is the largest byte total since the last
// call to takePeakBytes(). Thread-safe.
template <class T>
class BoundedQueue {
 public:
  explicit BoundedQueue(std::size_t capacity, std::size_t byteCapacity = 0)
      : capacity_(capacity), byteCapacity_(byteCapacity) {}

  // The notifications come after the lock is released: a consumer woken while the producer still
  // held it would wake only to block on the mutex (two context switches instead of one; the live
  // daemon's hand-overs are on its latency path).
  bool tryPush(T item, std::size_t cost = 0) {
    {
      std::lock_guard lock(mu_);
      if (closed_ || !fits(cost)) return false;
      append(std::move(item), cost);
    }
    notEmpty_.notify_one();
    return true;
  }
  // Waits for room; false only when the queue is closed.
  bool push(T item, std::size_t cost = 0) {
    {
      std::unique_lock lock(mu_);
      notFull_.wait(lock, [&] { return closed_ || fits(cost); });
      if (closed_) return false;
      append(std::move(item), cost);
    }
    notEmpty_.notify_one();
    return true;
  }
  // Appends whatever the bounds say; false only when the queue is closed.
  bool forcePush(T item, std::size_t cost = 0) {
    {
      std::lock_guard lock(mu_);
      if (closed_) return false;
      append(std::move(item), cost);
    }
    notEmpty_.notify_one();
    return true;
  }
  // Whether tryPush of an item of `cost` would succeed now.
  bool hasRoomFor(std::size_t cost) const {
    std::lock_guard lock(mu_);
    return !closed_ && fits(cost);
  }
  // Waits until an item of `cost` fits (or the queue is closed); false when closed.
  bool waitForRoom(std::size_t cost) {
    std::unique_lock lock(mu_);
    notFull_.wait(lock, [&] { return closed_ || fits(cost); });
    return !closed_;
  }
  // The next item; nullopt on timeout, or when closed and empty.
  std::optional<T> pop(std::chrono::milliseconds timeout) {
    std::optional<T> item;
    {
      std::unique_lock lock(mu_);
      if (!notEmpty_.wait_for(lock, timeout, [&] { return closed_ || !items_.empty(); }))
        return std::nullopt;
      if (items_.empty()) return std::nullopt;
      item.emplace(std::move(items_.front().first));
      bytes_ -= items_.front().second;
      items_.pop_front();  // the deque frees each block of items as the front leaves it
    }
    notFull_.notify_all();
    return item;
  }
  void close() {
    std::lock_guard lock(mu_);
    closed_ = true;
    notEmpty_.notify_all();
    notFull_.notify_all();
  }
  bool closedAndEmpty() const {
    std::lock_guard lock(mu_);
    return closed_ && items_.empty();
  }
  std::size_t size() const {
    std::lock_guard lock(mu_);
    return items_.size();
  }
  std::size_t bytes() const {
    std::lock_guard lock(mu_);
    return bytes_;
  }
  std::size_t capacity() const {
    std::lock_guard lock(mu_);
    return capacity_;
  }
  std::size_t byteCapacity() const {
    std::lock_guard lock(mu_);
    return byteCapacity_;
  }
  // The largest byte total since the previous call (then restarts from the current total).
  std::size_t takePeakBytes() {
    std::lock_guard lock(mu_);
    return std::exchange(peakBytes_, bytes_);
  }
  // New bounds (items already queued stay; producers wait or fail until below them).
  void setCapacity(std::size_t capacity) {
    {
      std::lock_guard lock(mu_);
      capacity_ = capacity;
    }
    notFull_.notify_all();
  }
  void setByteCapacity(std::size_t byteCapacity) {
    {
      std::lock_guard lock(mu_);
      byteCapacity_ = byteCapacity;
    }
    notFull_.notify_all();
  }

 private:
  bool fits(std::size_t cost) const {
    if (items_.empty()) return capacity_ > 0;
    return items_.size() < capacity_ && (byteCapacity_ == 0 || bytes_ + cost <= byteCapacity_);
  }
  void append(T&& item, std::size_t cost) {
    items_.emplace_back(std::move(item), cost);
    bytes_ += cost;
    if (bytes_ > peakBytes_) peakBytes_ = bytes_;
  }

  std::size_t capacity_;      // items
  std::size_t byteCapacity_;  // sum of costs; 0 = no byte bound
  mutable std::mutex mu_;
  std::condition_variable notEmpty_, notFull_;
  std::deque<std::pair<T, std::size_t>> items_;  // FIFO of (item, cost), at most capacity_
  std::size_t bytes_ = 0;                        // sum of the queued items' costs
  std::size_t peakBytes_ = 0;                    // largest bytes_ since takePeakBytes()
  bool closed_ = false;
};

}  // namespace staff::transport
