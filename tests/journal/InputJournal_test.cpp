// Tests of transport/InputJournal (docs/journal.md): segments rotate and read back as the packets
// appended (ICD raw packet files); the checkpoint says what was published and whether the run can
// be continued; retention removes other runs first and marks a run whose start it removed.
#include "journal/InputJournal.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "calibration/TransferFunctionSet.hpp"
#include "core/Error.hpp"
#include "support/TestSupport.hpp"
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
    j.start("run1", "cal", "pipe");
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
    j.start("run2", "cal", "pipe");
    j.sent("staff.sc1.wf.sr2", PublishTag{true, 1, 5, 4});
    j.sent("staff.sc1.dc.sr2", PublishTag{true, 1, 6, 0});
    j.sent("staff.status", PublishTag{true, 0, 0, 9});
    j.sent("staff.sc2.event", PublishTag{true, 2, 3, 2});
    j.batchDone();
    j.sent("staff.sc1.wf.sr2",
           PublishTag{true, 1, 7, 5});  // not followed by batchDone: not written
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
    j.start("run2", "cal", "pipe");
    j.closeClean();
  }
  InputJournal after(smallJournal(dir.file("j")));
  EXPECT_FALSE(after.recovery().recover);
  EXPECT_NE(after.recovery().reason.find("ended cleanly"), std::string::npos)
      << after.recovery().reason;
  EXPECT_EQ(after.recovery().positions.at(1), 6u);
}

TEST(InputJournal, RetentionRemovesOtherRunsFirstThenMarksTheRunPruned) {
  test::TempDir dir;
  const auto packets = test::makeStream(60);
  {
    InputJournal a(smallJournal(dir.file("j"), 4));
    a.start("old", "cal", "pipe");
    for (int i = 0; i < 20; ++i) a.append(packets[static_cast<std::size_t>(i)]);
    a.closeClean();
  }
  const int oldSegments = segmentFiles(dir.file("j"), "old");
  ASSERT_GE(oldSegments, 1);
  const auto more = test::makeStream(300);
  {
    InputJournal b(smallJournal(dir.file("j"), 4));
    b.start("new", "cal", "pipe");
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
    j.start("run3", "cal", "pipe");
    for (const auto& p : packets) j.append(p);
  }
  fs::remove(dir.file("j/" + InputJournal::segmentName("run3", 2)));
  InputJournal k(smallJournal(dir.file("j")));
  EXPECT_FALSE(k.recovery().recover);
  EXPECT_NE(k.recovery().reason.find("segment 2 is missing"), std::string::npos)
      << k.recovery().reason;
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

namespace staff::transport {
namespace {

// A run of `seconds` packets journalled and checkpointed (as after a batch sent), then killed.
struct KilledRun {
  test::TempDir dir;
  std::string journal = dir.file("j");
  std::vector<std::vector<std::uint8_t>> packets;
  KilledRun(int seconds, std::uint64_t segmentBytes = 4096) : packets(test::makeStream(seconds)) {
    JournalConfig c = smallJournal(journal);
    c.segmentBytes = segmentBytes;
    InputJournal j(c);
    j.start("run", "cal", "pipe");
    for (const auto& p : packets) EXPECT_TRUE(j.append(p));
    j.sent("staff.sc1.wf.sr2", PublishTag{true, 1, 10, 9});
    j.batchDone();
  }
  std::string segment(int n) const { return journal + "/" + InputJournal::segmentName("run", n); }
  JournalRecovery recover(std::uint64_t segmentBytes = 4096) const {
    JournalConfig c = smallJournal(journal);
    c.segmentBytes = segmentBytes;
    return InputJournal(c).recovery();
  }
};

void cutEnd(const std::string& path, std::uint64_t octets) {
  fs::resize_file(path, fs::file_size(path) - octets);
}

TEST(InputJournal, TheCheckpointNamesTheJournalItNeedsAndARestartVerifiesIt) {
  KilledRun k(120);
  const std::string cp = test::readFile(k.journal + "/checkpoint");
  std::uint64_t bytes = 0;
  for (const auto& p : k.packets) bytes += p.size();
  const JournalRecovery r = k.recover();
  ASSERT_TRUE(r.recover) << r.reason;
  EXPECT_EQ(r.checkpointed.packets, k.packets.size()) << cp;
  EXPECT_EQ(r.end, r.checkpointed);
  EXPECT_EQ(r.truncatedTailBytes, 0u);
  EXPECT_EQ(static_cast<std::size_t>(r.checkpointed.segment), r.segments.size());
  std::uint64_t hash = JournalPosition{}.hash;
  for (const auto& p : k.packets) hash = calibration::fnv1a(p.data(), p.size(), hash);
  EXPECT_EQ(r.checkpointed.hash, hash);
  EXPECT_GT(bytes, 4096u * 3);  // several segments
}

TEST(InputJournal, TheOnlySegmentDeletedStartsANewRun) {
  KilledRun k(30, 1 << 20);  // one segment
  ASSERT_TRUE(fs::exists(k.segment(1)));
  ASSERT_FALSE(fs::exists(k.segment(2)));
  fs::remove(k.segment(1));
  const JournalRecovery r = k.recover(1 << 20);
  EXPECT_FALSE(r.recover);
  EXPECT_NE(r.reason.find("journal segment 1 is missing (the checkpoint needs segments 1..1)"),
            std::string::npos)
      << r.reason;
}

TEST(InputJournal, ATornTailInsideTheCheckpointedPartStartsANewRun) {
  KilledRun k(30, 1 << 20);
  cutEnd(k.segment(1), 700);
  const JournalRecovery r = k.recover(1 << 20);
  EXPECT_FALSE(r.recover);
  EXPECT_NE(r.reason.find("cut short"), std::string::npos) << r.reason;
}

TEST(InputJournal, CorruptedOctetsStartANewRun) {
  for (const std::size_t at : {std::size_t{0}, std::size_t{1000}, std::size_t{3000}}) {
    KilledRun k(120);
    ASSERT_TRUE(fs::exists(k.segment(3)));  // segment 2 is a closed one
    auto bytes = test::readBytes(k.segment(2));
    std::mt19937 rng(20261217);
    for (std::size_t i = at; i < std::min(bytes.size(), at + 2000); ++i)
      bytes[i] = static_cast<std::uint8_t>(rng());
    test::writeBytes(k.segment(2), bytes);
    const JournalRecovery r = k.recover();
    EXPECT_FALSE(r.recover) << at;
    EXPECT_NE(r.reason.find("journal segment 2 is damaged"), std::string::npos) << r.reason;
  }
  // The same octets replaced by valid-looking other packets: framing passes, the hash does not.
  KilledRun k(60);
  const auto other = test::makeStream(60, 900'000'000'000'000'000LL);
  std::vector<std::uint8_t> seg = test::readBytes(k.segment(1));
  const auto replacement = test::concatenate(other);
  std::copy(replacement.begin(), replacement.begin() + static_cast<std::ptrdiff_t>(other[0].size()),
            seg.begin());
  ASSERT_EQ(other[0].size(), k.packets[0].size());
  test::writeBytes(k.segment(1), seg);
  const JournalRecovery r = k.recover();
  EXPECT_FALSE(r.recover);
  EXPECT_NE(r.reason.find("it was altered"), std::string::npos) << r.reason;
}

TEST(InputJournal, ATornWriteAfterTheCheckpointIsCutOffAndTheRunContinues) {
  KilledRun k(30, 1 << 20);
  const auto extra = test::makeStream(31);  // one more packet, half written at the kill
  const auto& last = extra.back();
  {
    std::ofstream out(k.segment(1), std::ios::binary | std::ios::app);
    out.write(reinterpret_cast<const char*>(last.data()),
              static_cast<std::streamsize>(last.size() / 2));
  }
  JournalConfig c = smallJournal(k.journal);
  c.segmentBytes = 1 << 20;
  {
    InputJournal j(c);
    ASSERT_TRUE(j.recovery().recover) << j.recovery().reason;
    EXPECT_EQ(j.recovery().truncatedTailBytes, last.size() / 2);
    j.start("run", "cal", "pipe");  // cuts the torn write off, goes on in segment 2
    EXPECT_TRUE(j.append(last));
  }
  std::uint64_t packets = 0;
  for (const auto& p : k.packets) packets += p.size() > 0;
  EXPECT_EQ(readSegments({k.segment(1)}), k.packets);
  InputJournal again(c);
  ASSERT_TRUE(again.recovery().recover) << again.recovery().reason;
  EXPECT_EQ(again.recovery().end.packets, packets + 1);
  EXPECT_EQ(again.recovery().segments.size(), 2u);
}

TEST(InputJournal, AFailedWriteIsStickyCreatesNoSegmentAndEndsTheRun) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  test::TempDir dir;
  const auto packets = test::makeStream(120);
  JournalConfig c = smallJournal(dir.file("j"));
  {
    InputJournal j(c);
    j.start("run", "cal", "pipe");
    // Segment 3 is a disk that is full: every write to it fails with ENOSPC.
    fs::create_symlink("/dev/full", dir.file("j/" + InputJournal::segmentName("run", 3)));
    std::size_t ok = 0, refused = 0;
    for (const auto& p : packets) (j.append(p) ? ok : refused)++;
    EXPECT_TRUE(j.failed());
    EXPECT_NE(j.failure().find("No space left on device"), std::string::npos) << j.failure();
    EXPECT_GT(ok, 0u);
    EXPECT_EQ(ok + refused, packets.size());
    EXPECT_EQ(j.packetsNotWritten(), refused);
    EXPECT_EQ(segmentFiles(dir.file("j")), 2);  // the failed one removed, none created after it
    j.sent("staff.sc1.wf.sr2", PublishTag{true, 1, 10, 9});
    j.batchDone();
    j.closeClean();  // after a failure the checkpoint stays write_failed
  }
  EXPECT_NE(test::readFile(dir.file("j/checkpoint")).find("write_failed 1"), std::string::npos);
  InputJournal after(c);
  EXPECT_FALSE(after.recovery().recover);
  EXPECT_NE(after.recovery().reason.find("a journal write failed"), std::string::npos)
      << after.recovery().reason;
}

TEST(InputJournal, RetentionNeverRemovesASegmentTheCheckpointNeeds) {
  test::TempDir dir;
  const auto packets = test::makeStream(300);
  JournalConfig c = smallJournal(dir.file("j"), 3);
  InputJournal j(c);
  j.start("run", "cal", "pipe");
  for (const auto& p : packets) {
    j.append(p);
    // Whenever a segment of the run is gone, the checkpoint on disk already says pruned.
    const std::string cp = test::readFile(dir.file("j/checkpoint"));
    if (!fs::exists(dir.file("j/" + InputJournal::segmentName("run", 1)))) {
      ASSERT_NE(cp.find("pruned 1"), std::string::npos) << cp;
    }
  }
  EXPECT_LE(segmentFiles(dir.file("j")), 3);
}

TEST(InputJournal, AnUnusableDirectoryIsAConfigurationError) {
  test::TempDir dir;
  JournalConfig c = smallJournal(dir.file(std::string(300, 'j')));
  try {
    c.checkDirectory();
    ADD_FAILURE() << "a 300-character name passed";
  } catch (const core::ConfigError& e) {
    EXPECT_EQ(e.field(), "journal.directory");
    EXPECT_NE(e.problem().find("300 characters long"), std::string::npos) << e.what();
  }
  test::writeBytes(dir.file("file"), {1});
  c = smallJournal(dir.file("file/j"));
  EXPECT_THROW(c.checkDirectory(), core::ConfigError);
  c = smallJournal(dir.file("not/yet/there"));
  EXPECT_NO_THROW(c.checkDirectory());        // created at start
  EXPECT_FALSE(fs::exists(dir.file("not")));  // the check creates nothing
}

}  // namespace
}  // namespace staff::transport
