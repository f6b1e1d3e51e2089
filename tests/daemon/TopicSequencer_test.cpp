// TopicSequencer: per-topic header.sequence numbers (docs/topics.md).
#include "daemon/TopicSequencer.hpp"

#include <gtest/gtest.h>

namespace staff::transport {
namespace {

TEST(TopicSequencer, CountsPerTopicFromZero) {
  TopicSequencer seq;
  EXPECT_EQ(seq.next("a"), 0u);
  EXPECT_EQ(seq.next("a"), 1u);
  EXPECT_EQ(seq.next("b"), 0u);
  EXPECT_EQ(seq.peek("a"), 2u);
  EXPECT_EQ(seq.peek("c"), 0u);
}

}  // namespace
}  // namespace staff::transport
