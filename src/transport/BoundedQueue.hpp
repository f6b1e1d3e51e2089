// A bounded multi-producer multi-consumer queue: the hand-over between staffd's threads.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <mutex>
#include <optional>

namespace staff::transport {

// Stores at most `capacity` items. Producers either fail fast (tryPush: live ingest never blocks,
// the caller counts the drop) or wait for room (push: replay applies back-pressure instead of
// dropping). close() wakes everyone; pop() then drains what is left and returns nullopt at the end.
// Thread-safe.
template <class T>
class BoundedQueue {
 public:
  explicit BoundedQueue(std::size_t capacity) : capacity_(capacity) {}

  // The notifications come after the lock is released: a consumer woken while the producer still
  // held it would wake only to block on the mutex (two context switches instead of one; the live
  // daemon's hand-overs are on its latency path).
  bool tryPush(T item) {
    {
      std::lock_guard lock(mu_);
      if (closed_ || items_.size() >= capacity_) return false;
      items_.push_back(std::move(item));
    }
    notEmpty_.notify_one();
    return true;
  }
  // Waits for room; false only when the queue is closed.
  bool push(T item) {
    {
      std::unique_lock lock(mu_);
      notFull_.wait(lock, [&] { return closed_ || items_.size() < capacity_; });
      if (closed_) return false;
      items_.push_back(std::move(item));
    }
    notEmpty_.notify_one();
    return true;
  }
  // The next item; nullopt on timeout, or when closed and empty.
  std::optional<T> pop(std::chrono::milliseconds timeout) {
    std::optional<T> item;
    {
      std::unique_lock lock(mu_);
      if (!notEmpty_.wait_for(lock, timeout, [&] { return closed_ || !items_.empty(); })) return std::nullopt;
      if (items_.empty()) return std::nullopt;
      item.emplace(std::move(items_.front()));
      items_.pop_front();
    }
    notFull_.notify_one();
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
  std::size_t capacity() const {
    std::lock_guard lock(mu_);
    return capacity_;
  }
  // A new bound (items already queued stay; producers wait or fail until below it).
  void setCapacity(std::size_t capacity) {
    std::lock_guard lock(mu_);
    capacity_ = capacity;
    notFull_.notify_all();
  }

 private:
  std::size_t capacity_;
  mutable std::mutex mu_;
  std::condition_variable notEmpty_, notFull_;
  std::deque<T> items_;  // FIFO, at most capacity_
  bool closed_ = false;
};

}  // namespace staff::transport
