// Issue 19 item 3 with the real staffd: a journalled daemon is killed, its journal damaged (the
// only segment deleted, the last 700 octets torn off, 2000 octets overwritten, the disk full on a
// 200 KiB tmpfs), and restarted. Every case must start a new run (a new run_id, a log line and a
// RUN_START event saying why) or continue exactly; a subscriber connected throughout never sees a
// sequence number or an SR2 sample index twice under one run id. Each test prints what it measured
// (docs/reliability.md, "Adversarial test (issue 19)").
#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "reliability/AdversarialSupport.hpp"

namespace staff::adversarial {
namespace {

namespace fs = std::filesystem;

// Shorter kernels than the CAA preset's (less FFTW planning at each start: this test is about the
// journal): the HBR output lags the decoded samples by Nkern/2.
constexpr int kHbrNkern = 2048;
constexpr std::uint64_t kHbrDelay = kHbrNkern / 2;

struct JournalRig {
  TempDir dir;
  std::string in = dir.ipc("in"), out = dir.ipc("out");
  std::string config = dir.file("staffd.textproto");
  std::string journal = dir.file("journal");
  std::uint16_t metricsPort = transport::test::freeLoopbackPort();
  explicit JournalRig(std::uint64_t segmentBytes, int retain = 1000) {
    std::ofstream(config) << "inputs { endpoint: \"" << in << "\" kind: PULL }\n"
                          << "transfer_functions { directory: \"" << STAFF_SOURCE_DIR
                          << "/config/transfer-functions\" }\n"
                          << "spacecraft { id: 1 }\n"
                          << "calibration { nbr { nkern: 256 } hbr { nkern: " << kHbrNkern
                          << " } }\n"
                          << "output { endpoint: \"" << out << "\" status_interval_s: 0.2 }\n"
                          << "metrics { address: \"127.0.0.1:" << metricsPort
                          << "\" }\n"
                          // Kills come while the kernel's tail is pending: no end-of-pass flush.
                          << "tracker { idle_flush_s: 600 }\n"
                          << "journal { directory: \"journal\" segment_bytes: " << segmentBytes
                          << " retain_segments: " << retain << " }\n";
  }
  std::unique_ptr<ChildProcess> start(const std::string& name) {
    return std::make_unique<ChildProcess>(std::vector<std::string>{staffdBin(), "--config", config},
                                          dir.file(name + ".out"), dir.file(name + ".err"));
  }
  std::string log(const std::string& name) {
    return transport::test::readFile(dir.file(name + ".err"));
  }
  std::vector<fs::path> segments() const {
    std::vector<fs::path> s;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(journal, ec))
      if (e.path().extension() == ".dwp") s.push_back(e.path());
    std::sort(s.begin(), s.end());
    return s;
  }
  bool ready() { return transport::test::httpGet(metricsPort, "/readyz", 500).status == 200; }
};

std::uint64_t publishedEnd(test::CollectingSub& sub) {
  std::uint64_t end = 0;
  for (const auto& p : sub.payloads("staff.sc1.wf.sr2")) {
    v1::WaveformBlock b;
    if (b.ParseFromString(p))
      end = std::max(end,
                     b.header().first_sample_index() + static_cast<std::uint64_t>(b.bx_nt_size()));
  }
  return end;
}

enum class Expect : std::uint8_t { kNewRun, kContinue };

struct Outcome {
  std::map<std::string, RunView> runs;
  std::string firstRun, secondRun;
  std::string logB;
};

// Runs A until the cut (quiescent: all but the HBR delay published), SIGKILL, `damage`, runs B with
// the rest of the stream, SIGTERM. What the subscriber saw, by run.
template <class Damage>
Outcome killDamageRestart(JournalRig& s, Damage&& damage, Expect expect) {
  const auto stream = journalStream();
  Outcome o;
  test::CollectingSub sub(s.out);
  auto a = s.start("a");
  EXPECT_TRUE(waitFor([&] { return sub.count("staff.status") > 0; }, 20s)) << s.log("a");
  // The cut: in the HBR segment (NBR 50 s x 25 + HBR 10 s x 450 samples), as StaffdJournal's.
  std::size_t cut = 0;
  std::uint64_t sent = 0;
  for (; cut < stream.packets.size() && sent < 1250 + 4500; ++cut)
    sent += test::scienceSamples(stream.packets[cut]);
  {
    test::PushClient push(s.in);
    for (std::size_t i = 0; i < cut; ++i) push.send(stream.packets[i]);
  }
  EXPECT_TRUE(waitFor(
      [&] {
        const auto st = lastStatus(sub);
        return st && st->spacecraft_size() == 1 && st->spacecraft(0).samples_decoded() == sent &&
               st->spacecraft(0).samples_published() + kHbrDelay == sent &&
               publishedEnd(sub) == st->spacecraft(0).samples_published();
      },
      120s))
      << s.log("a");
  std::this_thread::sleep_for(300ms);  // the checkpoint is renamed right after the batch is sent
  o.firstRun = test::headerOf("staff.status", sub.payloads("staff.status").back()).run_id();
  a->signal(SIGKILL);
  EXPECT_EQ(a->wait(20s), 128 + SIGKILL);

  damage();

  auto b = s.start("b");
  EXPECT_TRUE(waitFor([&] { return s.ready() || !b->running(); }, 60s)) << s.log("b");
  const std::uint64_t after = stream.samples - sent;
  {
    test::PushClient push(s.in);
    for (std::size_t i = cut; i < stream.packets.size(); ++i) push.send(stream.packets[i]);
  }
  const std::uint64_t decodedB = expect == Expect::kNewRun ? after : stream.samples;
  EXPECT_TRUE(waitFor(
      [&] {
        const auto st = lastStatus(sub);
        return st && st->header().run_id() != (expect == Expect::kNewRun ? o.firstRun : "") &&
               st->spacecraft_size() == 1 && st->spacecraft(0).samples_decoded() == decodedB;
      },
      60s))
      << s.log("b");
  std::this_thread::sleep_for(500ms);
  b->signal(SIGTERM);
  EXPECT_EQ(b->wait(30s), 0) << s.log("b");
  std::this_thread::sleep_for(300ms);
  sub.stop();
  o.runs = byRun(sub.all());
  o.secondRun = test::headerOf("staff.status", sub.payloads("staff.status").back()).run_id();
  o.logB = s.log("b");
  std::uint64_t seqRepeats = 0, indexRepeats = 0;
  for (const auto& [run, view] : o.runs) {
    const Repeats r = repeatsOf(view);
    seqRepeats += r.sequences;
    indexRepeats += r.indices;
  }
  std::printf(
      "journal damage: %zu run id(s); repeated under one run id: %llu SR2 indices, %llu sequence "
      "numbers\n",
      o.runs.size(), static_cast<unsigned long long>(indexRepeats),
      static_cast<unsigned long long>(seqRepeats));
  return o;
}

// The acceptance: nothing twice under one run id; a new run says why (log and RUN_START), and its
// SR2 output is exactly the samples pushed after the restart (indices 0.. once each).
void expectNewRun(const Outcome& o, const std::string& reason, std::uint64_t samplesAfter) {
  for (const auto& [run, view] : o.runs) {
    const Repeats r = repeatsOf(view);
    EXPECT_EQ(r.sequences, 0u) << "run " << run;
    EXPECT_EQ(r.indices, 0u) << "run " << run;
  }
  EXPECT_NE(o.secondRun, o.firstRun);
  EXPECT_EQ(o.runs.size(), 2u);
  EXPECT_NE(o.logB.find("journal_new_run"), std::string::npos) << o.logB;
  EXPECT_NE(o.logB.find(reason), std::string::npos) << o.logB;
  const auto it = o.runs.find(o.secondRun);
  ASSERT_NE(it, o.runs.end());
  bool runStart = false;
  for (const auto& e : it->second.events)
    runStart =
        runStart || (e.kind() == v1::RUN_START && e.detail().find(reason) != std::string::npos);
  EXPECT_TRUE(runStart) << "no RUN_START event naming '" << reason << "'";
  std::uint64_t next = 0;
  for (const auto& [a, b] : it->second.sr2) {
    EXPECT_EQ(a, next);
    next = b;
  }
  EXPECT_EQ(next, samplesAfter);
}

std::uint64_t samplesAfterCut() {
  const auto stream = journalStream();
  std::uint64_t sent = 0;
  for (std::size_t cut = 0; cut < stream.packets.size() && sent < 1250 + 4500; ++cut)
    sent += test::scienceSamples(stream.packets[cut]);
  return stream.samples - sent;
}

TEST(JournalDamage, TheOnlySegmentDeletedStartsANewRun) {
  JournalRig s(1 << 20);  // one segment holds the whole run
  const Outcome o = killDamageRestart(
      s,
      [&] {
        const auto segs = s.segments();
        ASSERT_EQ(segs.size(), 1u);
        fs::remove(segs[0]);
      },
      Expect::kNewRun);
  expectNewRun(o, "journal segment 1 is missing", samplesAfterCut());
}

TEST(JournalDamage, ATornTailOf700OctetsStartsANewRun) {
  JournalRig s(1 << 20);
  const Outcome o = killDamageRestart(
      s,
      [&] {
        const auto segs = s.segments();
        ASSERT_FALSE(segs.empty());
        fs::resize_file(segs.back(), fs::file_size(segs.back()) - 700);
      },
      Expect::kNewRun);
  expectNewRun(o, "it was cut short", samplesAfterCut());
}

TEST(JournalDamage, TwoThousandCorruptedOctetsStartANewRun) {
  JournalRig s(1 << 20);
  const Outcome o = killDamageRestart(
      s,
      [&] {
        const auto segs = s.segments();
        ASSERT_FALSE(segs.empty());
        auto bytes = transport::test::readBytes(segs.back().string());
        ASSERT_GT(bytes.size(), 6000u);
        std::mt19937 rng(19);
        for (std::size_t i = bytes.size() / 2; i < bytes.size() / 2 + 2000; ++i)
          bytes[i] = static_cast<std::uint8_t>(rng());
        transport::test::writeBytes(segs.back().string(), bytes);
      },
      Expect::kNewRun);
  expectNewRun(o, "is damaged", samplesAfterCut());
}

// The control: a torn write after the checkpointed part (half of the next packet at the end, as a
// kill in the middle of a write leaves it) is cut off and the run continues exactly.
TEST(JournalDamage, ATornWriteAfterTheCheckpointContinuesTheRunExactly) {
  JournalRig s(1 << 20);
  const auto stream = journalStream();
  std::size_t cut = 0;
  for (std::uint64_t n = 0; cut < stream.packets.size() && n < 1250 + 4500; ++cut)
    n += test::scienceSamples(stream.packets[cut]);
  const auto& next = stream.packets[cut];
  const std::size_t torn = next.size() / 2;
  const Outcome o = killDamageRestart(
      s,
      [&] {
        const auto segs = s.segments();
        ASSERT_FALSE(segs.empty());
        std::ofstream(segs.back(), std::ios::binary | std::ios::app)
            .write(reinterpret_cast<const char*>(next.data()), static_cast<std::streamsize>(torn));
      },
      Expect::kContinue);
  ASSERT_EQ(o.runs.size(), 1u);
  EXPECT_EQ(o.secondRun, o.firstRun);
  EXPECT_NE(o.logB.find("journal_continue"), std::string::npos) << o.logB;
  EXPECT_NE(o.logB.find("torn_tail_octets_cut=" + std::to_string(torn)), std::string::npos)
      << o.logB;
  const RunView& v = o.runs.begin()->second;
  const Repeats r = repeatsOf(v);
  EXPECT_EQ(r.sequences, 0u);
  EXPECT_EQ(r.indices, 0u);
  std::uint64_t end = 0;
  for (const auto& [a, b] : v.sr2) {
    EXPECT_EQ(a, end);
    end = b;
  }
  EXPECT_EQ(end, stream.samples);
}

// Disk full: the journal directory is a 200 KiB tmpfs, most of it taken by another file. The failed
// write is sticky and visible (/healthz 503, staff_journal_write_failed 1, the log with the errno),
// creates no segment, and the restart (after space is freed) is a new run.
TEST(JournalDamage, ADiskFullJournalFailsVisiblyAndTheRestartIsANewRun) {
  std::string why;
  if (!privateMountNamespace(why)) GTEST_SKIP() << "no private mount namespace here: " << why;
  JournalRig s(8192,
               8);  // small segments and retention: the case where main lost its real segments
  fs::create_directories(s.journal);
  ScopedTmpfs tmpfs(s.journal, "size=200k,mode=0755");
  if (!tmpfs.ok()) GTEST_SKIP() << "cannot mount a tmpfs here: " << tmpfs.error();
  {
    // 172 KiB of the 200 taken: the run fills the rest during its HBR part.
    std::vector<std::uint8_t> filler(172 * 1024, 0xA5);
    transport::test::writeBytes(s.journal + "/filler", filler);
  }
  const auto stream = journalStream();
  test::CollectingSub sub(s.out);
  auto a = s.start("a");
  ASSERT_TRUE(waitFor([&] { return sub.count("staff.status") > 0; }, 20s)) << s.log("a");
  std::size_t cut = 0;
  std::uint64_t sent = 0;
  for (; cut < stream.packets.size() && sent < 1250 + 4500; ++cut)
    sent += test::scienceSamples(stream.packets[cut]);
  {
    test::PushClient push(s.in);
    for (std::size_t i = 0; i < cut; ++i) push.send(stream.packets[i]);
  }
  // Live data still flows: everything decoded, published up to the kernel's delay.
  ASSERT_TRUE(waitFor(
      [&] {
        const auto st = lastStatus(sub);
        return st && st->spacecraft_size() == 1 && st->spacecraft(0).samples_decoded() == sent &&
               st->spacecraft(0).samples_published() + kHbrDelay == sent;
      },
      120s))
      << s.log("a");
  // EXPECT (not ASSERT) from here on: run against an older staffd, the test goes on to the restart
  // and counts what is published twice.
  EXPECT_TRUE(waitFor(
      [&] { return transport::test::httpGet(s.metricsPort, "/healthz").status == 503; }, 10s));
  const auto health = transport::test::httpGet(s.metricsPort, "/healthz");
  EXPECT_NE(health.body.find("journal write failed"), std::string::npos) << health.body;
  EXPECT_NE(health.body.find("No space left on device"), std::string::npos) << health.body;
  const std::string metrics = transport::test::httpGet(s.metricsPort, "/metrics").body;
  EXPECT_NE(metrics.find("staff_journal_write_failed 1"), std::string::npos);
  EXPECT_NE(metrics.find("staff_journal_packets_not_written_total"), std::string::npos);
  EXPECT_NE(s.log("a").find("journal_write_failed"), std::string::npos) << s.log("a");
  // No segment was created by a failing write: every segment holds packets.
  std::string listing;
  for (const auto& seg : s.segments()) {
    listing += seg.filename().string() + " " + std::to_string(fs::file_size(seg)) + "\n";
    EXPECT_GT(fs::file_size(seg), 0u) << seg;
  }
  const std::string checkpoint = transport::test::readFile(s.journal + "/checkpoint");
  EXPECT_TRUE(checkpoint.empty() || checkpoint.find("write_failed 1") != std::string::npos)
      << checkpoint;
  const std::string flag = checkpoint.empty() ? "(removed)"
                           : checkpoint.find("write_failed 1") != std::string::npos
                               ? "write_failed 1"
                               : "write_failed 0";
  std::printf("disk full: segments after the failure:\n%scheckpoint: %s; /healthz %d %s",
              listing.c_str(), flag.c_str(), health.status, health.body.c_str());
  const std::string firstRun =
      test::headerOf("staff.status", sub.payloads("staff.status").back()).run_id();
  a->signal(SIGKILL);
  ASSERT_EQ(a->wait(20s), 128 + SIGKILL);

  // Space freed (the operator's fix), restart: a new run, saying why.
  fs::remove(s.journal + "/filler");
  auto b = s.start("b");
  ASSERT_TRUE(waitFor([&] { return s.ready() || !b->running(); }, 60s)) << s.log("b");
  {
    test::PushClient push(s.in);
    for (std::size_t i = cut; i < stream.packets.size(); ++i) push.send(stream.packets[i]);
  }
  EXPECT_TRUE(waitFor(
      [&] {
        const auto st = lastStatus(sub);
        return st && st->header().run_id() != firstRun && st->spacecraft_size() == 1 &&
               st->spacecraft(0).samples_decoded() == stream.samples - sent;
      },
      60s))
      << s.log("b");
  std::this_thread::sleep_for(500ms);
  b->signal(SIGTERM);
  ASSERT_EQ(b->wait(30s), 0) << s.log("b");
  std::this_thread::sleep_for(300ms);
  sub.stop();
  Outcome o;
  o.runs = byRun(sub.all());
  o.firstRun = firstRun;
  o.secondRun = test::headerOf("staff.status", sub.payloads("staff.status").back()).run_id();
  o.logB = s.log("b");
  std::uint64_t seqRepeats = 0, indexRepeats = 0;
  for (const auto& [run, view] : o.runs) {
    seqRepeats += repeatsOf(view).sequences;
    indexRepeats += repeatsOf(view).indices;
  }
  std::printf(
      "disk full: %zu run id(s); repeated under one run id: %llu SR2 indices, %llu sequence "
      "numbers\n",
      o.runs.size(), static_cast<unsigned long long>(indexRepeats),
      static_cast<unsigned long long>(seqRepeats));
  expectNewRun(o, checkpoint.empty() ? "no checkpoint" : "a journal write failed",
               stream.samples - sent);
}

}  // namespace
}  // namespace staff::adversarial
