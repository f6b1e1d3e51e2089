// Tests of transport/Topics: names, kinds and spacecraft of the published topics (docs/topics.md).
#include "config/Topics.hpp"

#include <gtest/gtest.h>

namespace staff::transport {
namespace {

TEST(Topics, NamesKindsAndSpacecraft) {
  EXPECT_EQ(spacecraftTopic(3, "wf.sr2"), "staff.sc3.wf.sr2");
  EXPECT_EQ(topicKind("staff.sc3.wf.sr2"), TopicKind::kWaveformSr2);
  EXPECT_EQ(topicKind("staff.sc1.wf.gse"), TopicKind::kWaveformGse);
  EXPECT_EQ(topicKind("staff.sc2.dc.sr2"), TopicKind::kDcSr2);
  EXPECT_EQ(topicKind("staff.sc4.spectra.sr2"), TopicKind::kSpectraSr2);
  EXPECT_EQ(topicKind("staff.sc4.event"), TopicKind::kEvent);
  EXPECT_EQ(topicKind("staff.status"), TopicKind::kStatus);
  EXPECT_EQ(topicKind("staff.scx.event"), TopicKind::kUnknown);
  EXPECT_EQ(topicKind("staff.sc1.other"), TopicKind::kUnknown);
  EXPECT_EQ(topicSpacecraft("staff.sc4.event"), 4);
  EXPECT_EQ(topicSpacecraft("staff.status"), 0);
  EXPECT_EQ(standardTopics().size(), 33u);
  EXPECT_EQ(topicKind("staff.sc2.xcal"), TopicKind::kXcal);
  EXPECT_EQ(topicKind("staff.sc2.waves"), TopicKind::kWaves);
  EXPECT_EQ(topicKind("staff.sc2.noise"), TopicKind::kNoise);
  const auto retained = defaultRetainedTopics();
  ASSERT_EQ(retained.size(), 5u);
  EXPECT_EQ(retained[0], "staff.status");
  EXPECT_EQ(retained[4], "staff.sc4.dc.sr2");
}

}  // namespace
}  // namespace staff::transport
