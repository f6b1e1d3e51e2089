// Tests of transport/BoundedQueue: the item and octet bounds, the oversize item an empty queue
// always takes, forcePush past the bounds, the peak, and back-pressure.
#include "transport/BoundedQueue.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

namespace staff::transport {
namespace {

using namespace std::chrono_literals;

TEST(BoundedQueue, OctetBoundRefusesWhatDoesNotFitAndAnEmptyQueueTakesAnything) {
  BoundedQueue<int> q(100, 1000);
  EXPECT_TRUE(q.tryPush(1, 600));
  EXPECT_TRUE(q.hasRoomFor(400));
  EXPECT_FALSE(q.hasRoomFor(401));
  EXPECT_FALSE(q.tryPush(2, 401));
  EXPECT_TRUE(q.tryPush(3, 400));
  EXPECT_EQ(q.bytes(), 1000u);
  EXPECT_TRUE(q.tryPush(4, 0));  // a zero-cost item still fits the octets
  EXPECT_EQ(q.pop(0ms).value(), 1);
  EXPECT_EQ(q.pop(0ms).value(), 3);
  EXPECT_EQ(q.pop(0ms).value(), 4);
  EXPECT_EQ(q.bytes(), 0u);
  // Empty: one item of any size passes (nothing is ever too large to get through), then no more.
  EXPECT_TRUE(q.tryPush(5, 5000));
  EXPECT_FALSE(q.tryPush(6, 1));
  EXPECT_EQ(q.takePeakBytes(), 5000u);
  EXPECT_EQ(q.pop(0ms).value(), 5);
  EXPECT_EQ(q.takePeakBytes(), 5000u);  // the peak since the last call, then the current total
  EXPECT_EQ(q.takePeakBytes(), 0u);
}

TEST(BoundedQueue, ItemBoundStillHoldsAndForcePushIgnoresBoth) {
  BoundedQueue<int> q(2, 0);  // no octet bound
  EXPECT_TRUE(q.tryPush(1, 1u << 30));
  EXPECT_TRUE(q.tryPush(2, 1u << 30));
  EXPECT_FALSE(q.tryPush(3));
  EXPECT_TRUE(q.forcePush(3, 10));
  EXPECT_EQ(q.size(), 3u);
  q.close();
  EXPECT_FALSE(q.forcePush(4));
  EXPECT_EQ(q.pop(0ms).value(), 1);
}

TEST(BoundedQueue, PushWaitsForOctetsToBeFreed) {
  BoundedQueue<int> q(100, 100);
  ASSERT_TRUE(q.tryPush(1, 80));
  std::atomic<bool> pushed{false};
  std::thread producer([&] {
    EXPECT_TRUE(q.push(2, 50));
    pushed = true;
  });
  std::this_thread::sleep_for(50ms);
  EXPECT_FALSE(pushed.load());
  EXPECT_EQ(q.pop(1000ms).value(), 1);
  producer.join();
  EXPECT_TRUE(pushed.load());
  EXPECT_EQ(q.bytes(), 50u);
}

}  // namespace
}  // namespace staff::transport
