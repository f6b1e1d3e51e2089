// Tests of transport/InputJournal (docs/journal.md): segments rotate and read back as the packets
// appended (ICD raw packet files); the checkpoint says what was published and whether the run can
// be continued; retention removes other runs first and marks a run whose start it removed.
#include "transport/InputJournal.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "TransportTestSupport.hpp"
#include "core/Error.hpp"
#include "telemetry/RawFileReader.hpp"

namespace staff::transport {
namespace {

namespace fs = std::filesystem;

JournalConfig smallJournal(const std::string& dir, int retain = 1000) {
  JournalConfig c;
  c.directory = dir;
  c.segmentBytes = 4096;
  c.retainSegments = retain;
  return c;
}

std::vector<std::vector<std::uint8_t>> readSegments(const std::vector<std::string>& paths) {
  std::vector<std::vector<std::uint8_t>> out;
  for (const auto& p : paths) {
    std::ifstream in(p, std::ios::binary);
    telemetry::RawFileReader r(in);
    std::span<const std::uint8_t> pkt;
    std::uint64_t off = 0;
    while (r.next(pkt, off)) out.emplace_back(pkt.begin(), pkt.end());
  }
  return out;
}

int segmentFiles(const std::string& dir, const std::string& run = "") {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    n += name.ends_with(".dwp") && (run.empty() || name.starts_with("journal-" + run + "-"));
  }
  return n;
}

TEST(InputJournal, SegmentsRotateAndReadBackAsTheAppendedPackets) {
  test::TempDir dir;
  const auto packets = test::makeStream(60);
  std::uint64_t bytes = 0;
  {
    InputJournal j(smallJournal(dir.file("j")));
    EXPECT_FALSE(j.recovery().recover);
    j.start("run1", "cal");
    for (const auto& p : packets) {
      EXPECT_TRUE(j.append(p));
      bytes += p.size();
    }
    j.markFlush(10);
    j.markFlush(42);
  }  // killed: no closeClean
  EXPECT_GE(segmentFiles(dir.file("j")), static_cast<int>(bytes / 4096));
  InputJournal again(smallJournal(dir.file("j")));
  const JournalRecovery& r = again.recovery();
  ASSERT_TRUE(r.recover) << r.reason;
  EXPECT_EQ(r.runId, "run1");
  EXPECT_EQ(r.calibrationId, "cal");
  EXPECT_EQ(r.flushAfter, (std::vector<std::uint64_t>{10, 42}));
  EXPECT_EQ(readSegments(r.segments), packets);
  for (const auto& s : r.segments) EXPECT_LE(fs::file_size(s), 4096u);
}

TEST(InputJournal, CheckpointKeepsWhatWasSentAndTheCleanFlag) {
  test::TempDir dir;
  {
    InputJournal j(smallJournal(dir.file("j")));
    j.start("run2", "cal");
    j.sent("staff.sc1.wf.sr2", PublishTag{true, 1, 5, 4});
    j.sent("staff.sc1.dc.sr2", PublishTag{true, 1, 6, 0});
    j.sent("staff.status", PublishTag{true, 0, 0, 9});
    j.sent("staff.sc2.event", PublishTag{true, 2, 3, 2});
    j.batchDone();
    j.sent("staff.sc1.wf.sr2", PublishTag{true, 1, 7, 5});  // not followed by batchDone: not written
  }
  {
    InputJournal j(smallJournal(dir.file("j")));
    const JournalRecovery& r = j.recovery();
    ASSERT_TRUE(r.recover) << r.reason;
    EXPECT_EQ(r.positions, (std::map<int, std::uint64_t>{{1, 6}, {2, 3}}));
    EXPECT_EQ(r.sequences.at("staff.sc1.wf.sr2"), 5u);
    EXPECT_EQ(r.sequences.at("staff.sc1.dc.sr2"), 1u);
    EXPECT_EQ(r.sequences.at("staff.status"), 10u);
    // Continuing the run keeps the positions; a clean stop ends it.
    j.start("run2", "cal");
    j.closeClean();
  }
  InputJournal after(smallJournal(dir.file("j")));
  EXPECT_FALSE(after.recovery().recover);
  EXPECT_NE(after.recovery().reason.find("ended cleanly"), std::string::npos) << after.recovery().reason;
  EXPECT_EQ(after.recovery().positions.at(1), 6u);
}

TEST(InputJournal, RetentionRemovesOtherRunsFirstThenMarksTheRunPruned) {
  test::TempDir dir;
  const auto packets = test::makeStream(60);
  {
    InputJournal a(smallJournal(dir.file("j"), 4));
    a.start("old", "cal");
    for (int i = 0; i < 20; ++i) a.append(packets[static_cast<std::size_t>(i)]);
    a.closeClean();
  }
  const int oldSegments = segmentFiles(dir.file("j"), "old");
  ASSERT_GE(oldSegments, 1);
  const auto more = test::makeStream(300);
  {
    InputJournal b(smallJournal(dir.file("j"), 4));
    b.start("new", "cal");
    std::size_t i = 0;
    // Until the new run has four segments: the old run's go first, the new run is intact.
    for (; i < more.size() && segmentFiles(dir.file("j"), "new") < 4; ++i) b.append(more[i]);
    ASSERT_EQ(segmentFiles(dir.file("j"), "new"), 4);
    EXPECT_EQ(segmentFiles(dir.file("j"), "old"), 0);
    EXPECT_NE(test::readFile(dir.file("j/checkpoint")).find("pruned 0"), std::string::npos);
    for (; i < more.size(); ++i) b.append(more[i]);
  }
  EXPECT_LE(segmentFiles(dir.file("j")), 4);
  EXPECT_NE(test::readFile(dir.file("j/checkpoint")).find("pruned 1"), std::string::npos);
  InputJournal c(smallJournal(dir.file("j"), 4));
  EXPECT_FALSE(c.recovery().recover);
  EXPECT_NE(c.recovery().reason.find("retention"), std::string::npos) << c.recovery().reason;
}

TEST(InputJournal, AMissingSegmentStopsTheContinuation) {
  test::TempDir dir;
  const auto packets = test::makeStream(60);
  {
    InputJournal j(smallJournal(dir.file("j")));
    j.start("run3", "cal");
    for (const auto& p : packets) j.append(p);
  }
  fs::remove(dir.file("j/" + InputJournal::segmentName("run3", 2)));
  InputJournal k(smallJournal(dir.file("j")));
  EXPECT_FALSE(k.recovery().recover);
  EXPECT_NE(k.recovery().reason.find("segment 2 is missing"), std::string::npos) << k.recovery().reason;
}

TEST(InputJournal, InvalidSettingsAreRejected) {
  JournalConfig c = smallJournal("/tmp/unused");
  c.segmentBytes = 100;
  EXPECT_THROW(c.validate(), core::ConfigError);
  c = smallJournal("/tmp/unused");
  c.retainSegments = 0;
  EXPECT_THROW(c.validate(), core::ConfigError);
  c = smallJournal("/tmp/unused");
  c.fsyncIntervalS = 0;
  EXPECT_THROW(c.validate(), core::ConfigError);
  JournalConfig off;
  EXPECT_NO_THROW(off.validate());  // no directory: no journal
}

}  // namespace
}  // namespace staff::transport
