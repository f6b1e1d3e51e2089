// The restart re-prime state machine (src/daemon/JournalReprime.hpp, docs/journal.md).
#include "daemon/JournalReprime.hpp"

#include <gtest/gtest.h>

namespace staff::transport {
namespace {

OutgoingMessage message(bool deterministic) {
  OutgoingMessage m;
  m.topic = "staff.c1.wf.sr2";
  m.deterministic = deterministic;
  return m;
}

TEST(JournalReprime, NothingToReprimePublishesEverythingAndCountsPositions) {
  JournalReprime r(0);
  EXPECT_EQ(r.state(), JournalReprime::State::kLive);
  EXPECT_EQ(r.next(message(true)), JournalReprime::Verdict::kPublish);
  EXPECT_EQ(r.next(message(false)), JournalReprime::Verdict::kPublish);
  EXPECT_EQ(r.position(), 1u);  // only deterministic messages count
  EXPECT_FALSE(r.caughtUp());
  EXPECT_FALSE(r.journalEnd(1).has_value());
}

TEST(JournalReprime, SuppressesWhatWasPublishedThenRestampsThenCatchesUpOnce) {
  JournalReprime r(2);
  EXPECT_TRUE(r.priming());
  EXPECT_EQ(r.next(message(true)), JournalReprime::Verdict::kSuppress);
  // A non-deterministic message (a coalesced rejection) was never counted as published.
  EXPECT_EQ(r.next(message(false)), JournalReprime::Verdict::kRestamp);
  EXPECT_FALSE(r.caughtUp());
  EXPECT_EQ(r.next(message(true)), JournalReprime::Verdict::kSuppress);
  EXPECT_EQ(r.next(message(true)), JournalReprime::Verdict::kRestamp);  // new in the same batch
  EXPECT_EQ(r.suppressed(), 2u);
  EXPECT_TRUE(r.caughtUp());
  EXPECT_FALSE(r.caughtUp());
  EXPECT_EQ(r.state(), JournalReprime::State::kLive);
  EXPECT_EQ(r.next(message(true)), JournalReprime::Verdict::kPublish);
  EXPECT_EQ(r.position(), 4u);
  EXPECT_FALSE(r.journalEnd(1).has_value());
}

TEST(JournalReprime, AReRunShortOfWhatWasPublishedIsAbandonedSayingWhy) {
  JournalReprime r(3);
  EXPECT_EQ(r.next(message(true)), JournalReprime::Verdict::kSuppress);
  const auto why = r.journalEnd(2);
  ASSERT_TRUE(why.has_value());
  EXPECT_EQ(*why, "sc2: the journal re-run produced 1 of the 3 messages already published");
  EXPECT_EQ(r.state(), JournalReprime::State::kAbandoned);
  EXPECT_EQ(r.next(message(true)), JournalReprime::Verdict::kDrop);
  EXPECT_FALSE(r.caughtUp());
}

}  // namespace
}  // namespace staff::transport
