// Restart with the input journal (issue 8, docs/journal.md), with the real staffd process: a
// stream pushed over ZeroMQ, SIGKILL mid-stream, a restart with the same configuration, the rest
// pushed. One subscriber across both runs sees one run: no sample index published twice, none
// missing, contiguous sequence numbers, the events once, and SR2 equal to an uninterrupted
// `staff calibrate` of the whole stream.
#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "StaffdClients.hpp"
#include "pipeline/AnalyticStream.hpp"
#include "support/TestSupport.hpp"

namespace staff {
namespace {

using namespace std::chrono_literals;
using transport::test::ChildProcess;
using transport::test::TempDir;
using transport::test::waitFor;
using cd = std::complex<double>;

constexpr const char* kStaffd = STAFFD_BIN;
constexpr const char* kStaff = STAFF_CLI;

// NBR 50 s, HBR 20 s, NBR 30 s after a 5 s gap, a lost packet, the attitude from 15 s on.
pipeline::testing::StreamOut journalStream() {
  pipeline::testing::StreamSpec spec;
  spec.segments = {{core::BitRate::kNbr, 50.0, 0.0},
                   {core::BitRate::kHbr, 20.0, 0.0},
                   {core::BitRate::kNbr, 30.0, 5.0}};
  spec.dropScience = {20};
  spec.attitudeAtS = 15.0;
  spec.tones = {{Eigen::Vector3cd(cd(25, 0), cd(-10, 0), cd(5, 0)), 0.0},
                {Eigen::Vector3cd(cd(1, 0), cd(0, 1), cd(0.2, 0)), 3.0}};
  const frames::FrameChain chain{frames::FrameChainConfig{}};
  return pipeline::testing::makeStream(spec, chain);
}

struct JournalRig {
  TempDir dir;
  std::string in = dir.ipc("in"), out = dir.ipc("out");
  std::string config = dir.file("staffd.textproto");
  std::string journal = dir.file("journal");
  JournalRig() {
    std::ofstream(config)
        << "inputs { endpoint: \"" << in << "\" kind: PULL }\n"
        << "transfer_functions { directory: \"" << STAFF_SOURCE_DIR
        << "/config/transfer-functions\" }\n"
        << "spacecraft { id: 1 }\n"
        << "output { endpoint: \"" << out << "\" status_interval_s: 0.2 }\n"
        << "metrics { address: \"127.0.0.1:0\" }\n"
        // The kill comes while the kernel's tail is pending: no end-of-pass flush
        // in the meantime (tests/daemon/StaffdIdleFlush_test.cpp tests that).
        << "tracker { idle_flush_s: 600 }\n"
        // Small segments: the journal rotates several times during the test.
        << "journal { directory: \"journal\" segment_bytes: 4096 retain_segments: 1000 }\n";
  }
  std::unique_ptr<ChildProcess> start(const std::string& name) {
    return std::make_unique<ChildProcess>(std::vector<std::string>{kStaffd, "--config", config},
                                          dir.file(name + ".out"), dir.file(name + ".err"));
  }
  std::string log(const std::string& name) {
    return transport::test::readFile(dir.file(name + ".err"));
  }
};

// The last status message received (nullopt before the first).
std::optional<v1::Status> lastStatus(test::CollectingSub& sub) {
  const auto p = sub.payloads("staff.status");
  if (p.empty()) return std::nullopt;
  v1::Status s;
  if (!s.ParseFromString(p.back())) return std::nullopt;
  return s;
}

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

TEST(StaffdJournal, SigkillAndRestartContinueTheRunWithoutDuplicatesOrLoss) {
  const auto stream = journalStream();
  JournalRig s;
  auto a = s.start("a");
  test::CollectingSub sub(s.out);
  ASSERT_TRUE(waitFor([&] { return sub.count("staff.status") > 0; }, 20s)) << s.log("a");
  // The cut: in the middle of the HBR segment (NBR 50 s x 25 + HBR 10 s x 450 samples).
  std::size_t cut = 0;
  for (std::uint64_t n = 0; cut < stream.packets.size() && n < 1250 + 4500; ++cut)
    n += test::scienceSamples(stream.packets[cut]);
  std::uint64_t sentSamples = 0;
  {
    test::PushClient push(s.in);
    for (std::size_t i = 0; i < cut; ++i) {
      push.send(stream.packets[i]);
      sentSamples += test::scienceSamples(stream.packets[i]);
    }
  }
  // Quiescent before the kill: everything pushed decoded, everything but the HBR kernel's delay
  // (Nkern/2 = 2048 samples, caa preset, paper Table 1) published and received by the subscriber.
  // Then SIGKILL: no flush, no clean checkpoint.
  constexpr std::uint64_t kHbrDelay = 2048;
  ASSERT_TRUE(waitFor(
      [&] {
        const auto st = lastStatus(sub);
        return st && st->spacecraft_size() == 1 &&
               st->spacecraft(0).samples_decoded() == sentSamples &&
               st->spacecraft(0).samples_published() + kHbrDelay == sentSamples &&
               publishedEnd(sub) == st->spacecraft(0).samples_published();
      },
      120s))
      << s.log("a");
  std::this_thread::sleep_for(300ms);  // the checkpoint is renamed right after the batch is sent
  const std::uint64_t beforeKill = publishedEnd(sub);
  std::printf(
      "journal restart: cut after packet %zu of %zu, %llu of %llu samples sent before SIGKILL\n",
      cut, stream.packets.size(), static_cast<unsigned long long>(sentSamples),
      static_cast<unsigned long long>(stream.samples));
  a->signal(SIGKILL);
  ASSERT_EQ(a->wait(20s), 128 + SIGKILL);
  EXPECT_LT(beforeKill,
            sentSamples);  // the kernel's delay was pending: the restart must produce it
  std::string listing;
  int segments = 0;
  for (const auto& e : std::filesystem::directory_iterator(s.journal)) {
    listing += e.path().filename().string() + " " + std::to_string(e.file_size()) + "\n";
    segments += e.path().extension() == ".dwp";
  }
  ASSERT_GT(segments, 2) << "the journal should have rotated:\n" << listing << s.log("a");

  auto b = s.start("b");
  ASSERT_TRUE(waitFor(
      [&] { return s.log("b").find("re-primed from the journal") != std::string::npos; }, 60s))
      << s.log("b");
  {
    test::PushClient push(s.in);
    for (std::size_t i = cut; i < stream.packets.size(); ++i) push.send(stream.packets[i]);
  }
  ASSERT_TRUE(waitFor(
      [&] {
        const auto st = lastStatus(sub);
        return st && st->spacecraft_size() == 1 &&
               st->spacecraft(0).samples_decoded() == stream.samples;
      },
      60s))
      << s.log("b");
  std::this_thread::sleep_for(500ms);
  b->signal(SIGTERM);  // flushes the kernel's last half window
  ASSERT_EQ(b->wait(30s), 0) << s.log("b");
  std::this_thread::sleep_for(300ms);
  sub.stop();
  const auto all = sub.all();
  EXPECT_NE(s.log("b").find("continuing run"), std::string::npos) << s.log("b");

  // One run id throughout, every topic's sequence contiguous across the restart (a repeat of the
  // last number is a late-joiner re-send of a retained topic and is skipped, as staff tap does).
  std::set<std::string> runIds;
  std::map<std::string, std::vector<std::string>> unique;
  for (const auto& [topic, payloads] : all) {
    std::optional<std::uint64_t> last;
    for (const auto& p : payloads) {
      const v1::Header h = test::headerOf(topic, p);
      runIds.insert(h.run_id());
      if (last && h.sequence() == *last) continue;
      if (last)
        EXPECT_EQ(h.sequence(), *last + 1) << topic;
      else
        EXPECT_EQ(h.sequence(), 0u) << topic;
      last = h.sequence();
      unique[topic].push_back(p);
    }
  }
  EXPECT_EQ(runIds.size(), 1u);

  // The whole stream through staff calibrate: the uninterrupted reference.
  const std::string file = s.dir.file("stream.dwp");
  transport::test::writeBytes(file, transport::test::concatenate(stream.packets));
  ChildProcess cal({kStaff, "calibrate", file, "--config", s.config, "--frame", "sr2", "--out",
                    s.dir.file("ref.csv"), "--quiet"},
                   s.dir.file("cal.out"), s.dir.file("cal.err"));
  ASSERT_EQ(cal.wait(120s), 0) << transport::test::readFile(s.dir.file("cal.err"));
  const auto ref = test::readCalibrateCsv(s.dir.file("ref.csv"));
  ASSERT_EQ(ref.size(), stream.samples);

  // SR2: indices contiguous from 0 across both runs (none twice, none missing), values equal.
  std::uint64_t next = 0;
  double worst = 0.0;
  for (const auto& p : unique["staff.sc1.wf.sr2"]) {
    v1::WaveformBlock blk;
    ASSERT_TRUE(blk.ParseFromString(p));
    ASSERT_EQ(blk.header().first_sample_index(), next)
        << "duplicated or missing samples at " << next;
    for (int i = 0; i < blk.bx_nt_size(); ++i) {
      const auto& row = ref.at(next + static_cast<std::uint64_t>(i));
      EXPECT_EQ(blk.tt2000_ns(i), row.t);
      EXPECT_EQ(blk.quality(i), row.q) << next + i;
      const double v[3] = {blk.bx_nt(i), blk.by_nt(i), blk.bz_nt(i)};
      for (int c = 0; c < 3; ++c) {
        if (std::isnan(row.b[c]))
          EXPECT_TRUE(std::isnan(v[c]));
        else
          worst = std::max(worst, std::abs(v[c] - row.b[c]) / std::max(1.0, std::abs(row.b[c])));
      }
    }
    next += static_cast<std::uint64_t>(blk.bx_nt_size());
  }
  EXPECT_EQ(next, stream.samples);
  EXPECT_LE(worst, 1e-9);
  std::printf(
      "journal restart: %llu SR2 samples before SIGKILL, %llu in all, max relative difference to "
      "an "
      "uninterrupted staff calibrate %.2e\n",
      static_cast<unsigned long long>(beforeKill), static_cast<unsigned long long>(next), worst);

  // GSE indices strictly increasing (never twice); the events once each.
  std::uint64_t gseEnd = 0;
  for (const auto& p : unique["staff.sc1.wf.gse"]) {
    v1::WaveformBlock blk;
    ASSERT_TRUE(blk.ParseFromString(p));
    EXPECT_GE(blk.header().first_sample_index(), gseEnd);
    gseEnd = blk.header().first_sample_index() + static_cast<std::uint64_t>(blk.bx_nt_size());
  }
  std::vector<std::string> starts;
  std::map<v1::EventKind, int> kinds;
  for (const auto& p : unique["staff.sc1.event"]) {
    v1::Event e;
    ASSERT_TRUE(e.ParseFromString(p));
    kinds[e.kind()]++;
    if (e.kind() == v1::SEGMENT_START) starts.push_back(e.reason());
  }
  EXPECT_EQ(starts,
            (std::vector<std::string>{"first", "sequence_jump", "rate_change", "rate_change"}));
  EXPECT_EQ(kinds[v1::SEGMENT_END], 4);
  EXPECT_EQ(kinds[v1::SPIN_MODEL_START], 1);
  EXPECT_EQ(kinds[v1::ATTITUDE_UPDATE], 1);
}

TEST(StaffdJournal, CleanStopStartsANewRun) {
  const auto stream = journalStream();
  JournalRig s;
  std::string firstRun;
  {
    auto a = s.start("a");
    test::CollectingSub sub(s.out);
    ASSERT_TRUE(waitFor([&] { return sub.count("staff.status") > 0; }, 20s)) << s.log("a");
    {
      test::PushClient push(s.in);
      for (std::size_t i = 0; i < 40; ++i) push.send(stream.packets[i]);
    }
    ASSERT_TRUE(waitFor([&] { return sub.count("staff.sc1.wf.sr2") > 0; }, 30s)) << s.log("a");
    a->signal(SIGTERM);
    ASSERT_EQ(a->wait(30s), 0) << s.log("a");
    firstRun = test::headerOf("staff.status", sub.payloads("staff.status").front()).run_id();
  }
  const std::string checkpoint = transport::test::readFile(s.journal + "/checkpoint");
  EXPECT_NE(checkpoint.find("clean 1"), std::string::npos) << checkpoint;
  auto b = s.start("b");
  test::CollectingSub sub(s.out);
  ASSERT_TRUE(waitFor([&] { return sub.count("staff.status") > 0; }, 20s)) << s.log("b");
  const v1::Header h = test::headerOf("staff.status", sub.payloads("staff.status").front());
  EXPECT_NE(h.run_id(), firstRun);
  EXPECT_NE(s.log("b").find("ended cleanly"), std::string::npos) << s.log("b");
}

TEST(StaffdJournal, ARunLongerThanTheJournalRestartsAsANewRun) {
  const auto stream = journalStream();
  JournalRig s;
  // Two segments of 4 KiB kept: the run outgrows them and its first segments are removed.
  std::string text = transport::test::readFile(s.config);
  const auto at = text.find("retain_segments: 1000");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 21, "retain_segments: 2");
  std::ofstream(s.config) << text;
  auto a = s.start("a");
  test::CollectingSub sub(s.out);
  ASSERT_TRUE(waitFor([&] { return sub.count("staff.status") > 0; }, 20s)) << s.log("a");
  const std::string firstRun =
      test::headerOf("staff.status", sub.payloads("staff.status").front()).run_id();
  {
    test::PushClient push(s.in);
    for (std::size_t i = 0; i < 90; ++i) push.send(stream.packets[i]);  // into HBR: many segments
  }
  ASSERT_TRUE(waitFor(
      [&] {
        return transport::test::readFile(s.journal + "/checkpoint").find("pruned 1") !=
               std::string::npos;
      },
      30s))
      << transport::test::readFile(s.journal + "/checkpoint");
  a->signal(SIGKILL);
  ASSERT_EQ(a->wait(20s), 128 + SIGKILL);
  auto b = s.start("b");
  ASSERT_TRUE(waitFor(
      [&] {
        const auto p = sub.payloads("staff.status");
        return !p.empty() && test::headerOf("staff.status", p.back()).run_id() != firstRun;
      },
      30s))
      << s.log("b");
  EXPECT_NE(s.log("b").find("lost its first journal segments to retention"), std::string::npos)
      << s.log("b");
}

TEST(StaffdJournal, BadJournalSettingsNameTheLine) {
  TempDir dir;
  std::ofstream(dir.file("bad.textproto"))
      << "spacecraft { id: 1 }\n"
      << "transfer_functions { directory: \"" << STAFF_SOURCE_DIR
      << "/config/transfer-functions\" }\n"
      << "journal {\n  directory: \"j\"\n  retain_segments: 0\n}\n";
  ChildProcess bad({kStaffd, "--check-config", dir.file("bad.textproto")}, dir.file("b.out"),
                   dir.file("b.err"));
  EXPECT_EQ(bad.wait(30s), 2);
  const std::string err = transport::test::readFile(dir.file("b.err"));
  EXPECT_NE(err.find("bad.textproto:5:"), std::string::npos) << err;
  EXPECT_NE(err.find("retain_segments"), std::string::npos) << err;

  std::ofstream(dir.file("wait.textproto"))
      << "spacecraft { id: 1 }\n"
      << "transfer_functions { directory: \"" << STAFF_SOURCE_DIR
      << "/config/transfer-functions\" }\n"
      << "journal {\n  directory: \"j\"\n  resume_wait_s: -1\n}\n";
  ChildProcess wait({kStaffd, "--check-config", dir.file("wait.textproto")}, dir.file("w.out"),
                    dir.file("w.err"));
  EXPECT_EQ(wait.wait(30s), 2);
  const std::string werr = transport::test::readFile(dir.file("w.err"));
  EXPECT_NE(werr.find("journal.resume_wait_s"), std::string::npos) << werr;
}

}  // namespace
}  // namespace staff

namespace staff {
namespace {

// Not part of ctest (DISABLED_): SIGKILL at arbitrary moments while packets stream in and output
// is being published, then a restart; reports per trial what the subscriber saw. Run with
//   build/tests/daemon/daemon_tests --gtest_also_run_disabled_tests
//   --gtest_filter='*KillWhileStreaming*'
// The guarantees it illustrates are in docs/journal.md (repeats and losses only around the kill).
TEST(StaffdJournal, DISABLED_KillWhileStreamingReport) {
  const auto stream = journalStream();
  for (int trial = 0; trial < 5; ++trial) {
    JournalRig s;
    auto a = s.start("a");
    test::CollectingSub sub(s.out);
    ASSERT_TRUE(waitFor([&] { return sub.count("staff.status") > 0; }, 20s));
    std::atomic<bool> done{false};
    std::thread pusher([&] {
      test::PushClient push(s.in);
      for (const auto& p : stream.packets) {
        push.send(p);
        std::this_thread::sleep_for(20ms);
      }
      done = true;
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(600 + 350 * trial));
    a->signal(SIGKILL);
    a->wait(20s);
    const std::size_t before = sub.count("staff.sc1.wf.sr2");
    auto b = s.start("b");
    pusher.join();
    waitFor(
        [&] {
          const auto p = sub.payloads("staff.status");
          v1::Status st;
          return !p.empty() && st.ParseFromString(p.back()) && st.spacecraft_size() == 1 &&
                 st.spacecraft(0).queue_depth() == 0 && st.input_done() == false &&
                 st.spacecraft(0).samples_decoded() + 25 * 3 >=
                     stream.samples;  // allow a lost packet or so
        },
        60s);
    std::this_thread::sleep_for(1s);
    b->signal(SIGTERM);
    b->wait(30s);
    std::this_thread::sleep_for(300ms);
    sub.stop();
    std::set<std::uint64_t> seqs;
    std::uint64_t repeats = 0, maxSeq = 0, samples = 0, overlap = 0, end = 0;
    for (const auto& p : sub.payloads("staff.sc1.wf.sr2")) {
      v1::WaveformBlock blk;
      blk.ParseFromString(p);
      if (!seqs.insert(blk.header().sequence()).second) {
        ++repeats;
        continue;
      }
      maxSeq = std::max(maxSeq, blk.header().sequence());
      if (blk.header().first_sample_index() < end)
        overlap += end - blk.header().first_sample_index();
      end = std::max(
          end, blk.header().first_sample_index() + static_cast<std::uint64_t>(blk.bx_nt_size()));
      samples += static_cast<std::uint64_t>(blk.bx_nt_size());
    }
    std::int64_t missingInput = 0;
    for (const auto& p : sub.payloads("staff.sc1.event")) {
      v1::Event e;
      e.ParseFromString(p);
      if (e.kind() == v1::GAP && e.has_missing_samples()) missingInput += e.missing_samples();
    }
    std::printf(
        "trial %d: sr2 messages before kill %zu; repeated sequences %llu; missing sequences %llu; "
        "samples "
        "published %llu of %llu sent; index overlap %llu; GAP-reported missing samples %lld (25 by "
        "design)\n",
        trial, before, static_cast<unsigned long long>(repeats),
        static_cast<unsigned long long>(maxSeq + 1 - seqs.size()),
        static_cast<unsigned long long>(samples), static_cast<unsigned long long>(stream.samples),
        static_cast<unsigned long long>(overlap), static_cast<long long>(missingInput));
  }
}

}  // namespace
}  // namespace staff
