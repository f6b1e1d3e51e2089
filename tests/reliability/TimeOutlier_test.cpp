// Issue 19 item 1 through the real staffd: one valid-CRC packet must not decide a stream's time
// base (ICD 8 v1.2, "Time and count together"). The attacks are written by the independent Python
// encoder (tests/reliability/make_time_attacks.py on tests/data/make_golden.py), one per
// spacecraft, pushed live over ZeroMQ:
//   SC1  30 packets, one with the next count and a time 1 h ahead, 89 from the old time base;
//   SC2  an on-board clock reset: counts follow on, every time from packet 30 on 3 h back (70
//        packets), the sun pulses with it;
//   SC3  as SC1 with the bad packet at CUC coarse 0xFFFFFFFF;
//   SC4  a sun pulse at CUC coarse 0xFFFFFFFF with the next count.
// What must come out follows from the ICD rules (make_time_attacks.py writes it with the packets):
// every genuine sample published once at its own time, the bad packet counted as time_outlier,
// no packet late, the clock reset a time step, staff_missing_samples_total the one lost packet.
// The second test kills staffd (SIGKILL, input journal on) while a candidate and a half-confirmed
// clock step are held, restarts it and checks that the run goes on as if uninterrupted.
//
// STAFF_TEST_STAFFD=<path> runs another staffd binary (docs/reliability.md measured the previous
// main with it); the default is the one built here.
#include <gtest/gtest.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

#include "core/Time.hpp"
#include "reliability/DaemonHarness.hpp"
#include "telemetry/Packets.hpp"

namespace staff::reliability {
namespace {

using namespace std::chrono_literals;
using transport::test::ChildProcess;
using transport::test::readFile;
using transport::test::TempDir;
using transport::test::waitFor;

std::string staffdBinary() {
  const char* other = std::getenv("STAFF_TEST_STAFFD");
  return other && *other ? other : kStaffd;
}

struct Attack {
  std::string name;
  int sc = 0;
  std::vector<std::vector<std::uint8_t>> messages;  // in sending order
  struct Science {
    int seq;
    core::Tt2000Ns t0;
    int n;
  };
  std::vector<Science> science;        // the genuine science packets, in stream order
  std::vector<core::Tt2000Ns> pulses;  // the genuine sun pulses
  std::map<std::string, std::int64_t> expect;

  std::uint64_t samples() const {
    std::uint64_t s = 0;
    for (const auto& p : science) s += static_cast<std::uint64_t>(p.n);
    return s;
  }
  // The genuine sample times in stream order (ICD 3 time, k / 25 Hz after it).
  std::vector<core::Tt2000Ns> sampleTimes() const {
    std::vector<core::Tt2000Ns> t;
    for (const auto& p : science) {
      const core::SampleClock clock(p.t0, 25);
      for (int k = 0; k < p.n; ++k) t.push_back(clock.timeNs(k));
    }
    return t;
  }
};

// Runs the Python encoder and reads what it wrote.
std::vector<Attack> makeAttacks(const TempDir& dir) {
  const std::string out = dir.file("attacks");
  if (std::string(STAFF_PYTHON3).empty()) {
    ADD_FAILURE() << "python3 was not found at configure time: the attacks cannot be written";
    return {};
  }
  ChildProcess py({STAFF_PYTHON3, STAFF_SOURCE_DIR "/tests/reliability/make_time_attacks.py", out},
                  dir.file("py.out"), dir.file("py.err"));
  EXPECT_EQ(py.wait(60s), 0) << readFile(dir.file("py.err"));
  std::vector<Attack> attacks;
  std::ifstream m(out + "/manifest.txt");
  for (std::string line; std::getline(m, line);) {
    std::istringstream in(line);
    std::string what;
    in >> what;
    if (what == "attack") {
      Attack a;
      std::string file;
      in >> a.name >> a.sc >> file;
      const auto bytes = transport::test::readBytes(out + "/" + file);
      for (std::size_t at = 0; at + telemetry::kPrimaryHeaderSize <= bytes.size();) {
        const std::size_t len =
            telemetry::kPrimaryHeaderSize + ((bytes[at + 4] << 8) | bytes[at + 5]) + 1;
        a.messages.emplace_back(bytes.begin() + static_cast<std::ptrdiff_t>(at),
                                bytes.begin() + static_cast<std::ptrdiff_t>(at + len));
        at += len;
      }
      attacks.push_back(std::move(a));
    } else if (what == "science" || what == "pulse") {
      int seq = 0, n = 0;
      std::uint32_t coarse = 0;
      unsigned fine = 0;
      in >> seq >> coarse >> fine;
      const core::Tt2000Ns t = core::cucToTt2000({coarse, static_cast<std::uint16_t>(fine)});
      if (what == "science") {
        in >> n;
        attacks.back().science.push_back({seq, t, n});
      } else {
        attacks.back().pulses.push_back(t);
      }
    } else if (what == "expect") {
      std::string key;
      std::int64_t v = 0;
      in >> key >> v;
      attacks.back().expect[key] = v;
    }
  }
  EXPECT_EQ(attacks.size(), 4u);
  return attacks;
}

// Spacecraft 1..`spacecraft`, a PULL input, lossless output; `extra` appended (journal, tracker).
std::string writeAttackConfig(const TempDir& dir, int spacecraft, const std::string& in,
                              const std::string& out, const std::string& extra) {
  std::ostringstream c;
  c << "inputs { endpoint: \"" << in << "\" kind: PULL }\n"
    << "transfer_functions { directory: \"" << STAFF_SOURCE_DIR
    << "/config/transfer-functions\" }\n"
    << "calibration { preset: \"caa\" }\n";
  for (int sc = 1; sc <= spacecraft; ++sc) c << "spacecraft { id: " << sc << " }\n";
  c << "output { endpoint: \"" << out
    << "\" status_interval_s: 0.2 send_high_water_mark: 0 queue_messages: 1000000 linger_s: 30 }\n"
    << "metrics { address: \"127.0.0.1:0\" }\n"
    << extra;
  const std::string path = dir.file("staffd.textproto");
  std::ofstream(path) << c.str();
  return path;
}

std::optional<v1::Status> lastStatus(Subscriber& sub) {
  v1::Status s;
  if (!s.ParseFromString(sub.last("staff.status"))) return std::nullopt;
  return s;
}

const v1::SpacecraftStatus* scStatus(const v1::Status& s, int sc) {
  for (const auto& x : s.spacecraft())
    if (static_cast<int>(x.spacecraft()) == sc) return &x;
  return nullptr;
}

std::string topic(int sc, const std::string& what) {
  return "staff.sc" + std::to_string(sc) + "." + what;
}

// SR2 blocks of one spacecraft with their sequence numbers deduplicated (a repeat of the last
// number is a late-joiner re-send), checked contiguous from 0 in both indices and sequences.
std::vector<v1::WaveformBlock> uniqueSr2(const std::map<std::string, std::vector<std::string>>& all,
                                         int sc) {
  std::vector<v1::WaveformBlock> out;
  const auto it = all.find(topic(sc, "wf.sr2"));
  if (it == all.end()) return out;
  std::optional<std::uint64_t> last;
  std::uint64_t next = 0;
  for (const auto& p : it->second) {
    v1::WaveformBlock b;
    EXPECT_TRUE(b.ParseFromString(p));
    if (last && b.header().sequence() == *last) continue;
    EXPECT_EQ(b.header().sequence(), last ? *last + 1 : 0)
        << "sc" << sc << ": a message missing or repeated";
    last = b.header().sequence();
    EXPECT_EQ(b.header().first_sample_index(), next)
        << "sc" << sc << ": SR2 indices must be contiguous, each once";
    next = b.header().first_sample_index() + static_cast<std::uint64_t>(b.tt2000_ns_size());
    out.push_back(std::move(b));
  }
  return out;
}

TEST(TimeOutlier, EveryAttackOfIssue19Item1LosesNoGenuineSample) {
  TempDir dir;
  const auto attacks = makeAttacks(dir);
  ASSERT_EQ(attacks.size(), 4u);
  const std::string in = dir.ipc("in"), out = dir.ipc("out");
  const std::string cfg = writeAttackConfig(dir, 4, in, out, "");
  ChildProcess staffd({staffdBinary(), "--config", cfg}, dir.file("staffd.out"),
                      dir.file("staffd.err"));
  Subscriber sub(out);
  ASSERT_TRUE(waitFor([&] { return sub.count("staff.status") > 0; }, 60s))
      << readFile(dir.file("staffd.err"));
  std::uint64_t sent = 0;
  {
    test::PushClient push(in);
    for (const auto& a : attacks)
      for (const auto& m : a.messages) {
        push.send(m);
        ++sent;
      }
    ASSERT_TRUE(waitFor(
        [&] {
          const auto s = lastStatus(sub);
          return s && s->messages_offered() >= sent;
        },
        120s))
        << readFile(dir.file("staffd.err"));
  }
  const std::uint16_t port = loggedMetricsPort(readFile(dir.file("staffd.err")));
  ASSERT_NE(port, 0);
  const std::string metrics = transport::test::httpGet(port, "/metrics").body;
  staffd.signal(SIGTERM);
  ASSERT_EQ(staffd.wait(120s), 0) << readFile(dir.file("staffd.err"));
  ASSERT_TRUE(waitFor([&] { return sub.sawFinalStatus(); }, 60s));
  const auto all = sub.take();
  v1::Status last;
  ASSERT_TRUE(last.ParseFromString(all.at("staff.status").back()));

  std::int64_t outliers = 0;
  for (const auto& a : attacks) {
    SCOPED_TRACE(a.name);
    const auto blocks = uniqueSr2(all, a.sc);
    const auto expectedTimes = a.sampleTimes();
    std::uint64_t published = 0, timeMismatches = 0, noSpinModel = 0;
    for (const auto& b : blocks) {
      for (int i = 0; i < b.tt2000_ns_size(); ++i, ++published) {
        if (published < expectedTimes.size() && b.tt2000_ns(i) != expectedTimes[published])
          ++timeMismatches;
        const core::Tt2000Ns t = b.tt2000_ns(i);
        // Between the first and the last genuine pulse the spin model must hold (not frozen).
        if (!a.pulses.empty() && t >= a.pulses.front() && t <= a.pulses.back() &&
            (b.quality(i) & core::kNoSpinModel))
          ++noSpinModel;
      }
    }
    const auto* st = scStatus(last, a.sc);
    ASSERT_NE(st, nullptr);
    const double missing =
        scrapeSum(metrics, "staff_missing_samples_total", "sc=\"" + std::to_string(a.sc) + "\"");
    const double steps =
        scrapeSum(metrics, "staff_time_steps_total", "sc=\"" + std::to_string(a.sc) + "\"");
    std::printf(
        "attack %s (sc%d): SR2 samples published %llu of %llu genuine; missing_samples %.0f; time "
        "steps %.0f; "
        "segments %llu; samples without a spin model between the pulses %llu\n",
        a.name.c_str(), a.sc, static_cast<unsigned long long>(published),
        static_cast<unsigned long long>(a.samples()), missing, steps,
        static_cast<unsigned long long>(st->segments()),
        static_cast<unsigned long long>(noSpinModel));
    EXPECT_EQ(published, a.samples());
    EXPECT_EQ(timeMismatches, 0u);
    EXPECT_EQ(noSpinModel, 0u);
    EXPECT_EQ(st->samples_decoded(), a.samples());
    EXPECT_EQ(st->samples_published(), a.samples());
    EXPECT_EQ(static_cast<std::int64_t>(st->missing_samples()), a.expect.at("missing_samples"));
    EXPECT_EQ(missing, static_cast<double>(a.expect.at("missing_samples")));
    EXPECT_EQ(static_cast<std::int64_t>(st->segments()), a.expect.at("segments"));
    EXPECT_EQ(static_cast<std::int64_t>(st->time_steps()), a.expect.at("time_steps"));
    EXPECT_EQ(steps, static_cast<double>(a.expect.at("time_steps")));
    outliers += a.expect.at("rejected.time_outlier");
    // The spin period the DC field reports at the end is the genuine one.
    const auto dc = all.find(topic(a.sc, "dc.sr2"));
    ASSERT_NE(dc, all.end());
    v1::DcField d;
    ASSERT_TRUE(d.ParseFromString(dc->second.back()));
    EXPECT_NEAR(d.spin_period_s(), 4.0, 1e-3);
  }
  const auto reason = [&](const std::string& r) {
    const auto it = last.rejected_by_reason().find(r);
    return it == last.rejected_by_reason().end() ? std::uint64_t{0} : it->second;
  };
  std::printf("rejected: time_outlier %llu, late %llu, total %llu of %llu packets\n",
              static_cast<unsigned long long>(reason("time_outlier")),
              static_cast<unsigned long long>(reason("late")),
              static_cast<unsigned long long>(last.packets_rejected()),
              static_cast<unsigned long long>(sent));
  EXPECT_EQ(reason("late"), 0u);
  EXPECT_EQ(reason("time_outlier"), static_cast<std::uint64_t>(outliers));
  EXPECT_EQ(last.packets_rejected(), static_cast<std::uint64_t>(outliers));
  EXPECT_EQ(scrapeSum(metrics, "staff_packets_rejected_total", "reason=\"time_outlier\""),
            static_cast<double>(outliers));
  EXPECT_EQ(scrapeSum(metrics, "staff_packets_rejected_total", "reason=\"late\""), 0.0);
  EXPECT_EQ(scrapeSum(metrics, "staff_time_steps_total", "kind=\"science\""), 1.0);
  EXPECT_EQ(scrapeSum(metrics, "staff_time_steps_total", "kind=\"sun_pulse\""), 1.0);
}

// SIGKILL while SC1's candidate (the packet 1 h ahead) and SC2's clock step (the first packet 3 h
// back and one after it, one short of the confirmation) are held; restart from the input journal;
// the rest of both streams. One run: no index published twice, none missing, and SR2 equal to
// `staff calibrate` of each whole stream (the uninterrupted decision).
TEST(TimeOutlier, ARestartFromTheJournalDecidesAHeldCandidateAlike) {
  TempDir dir;
  auto attacks = makeAttacks(dir);
  ASSERT_EQ(attacks.size(), 4u);
  attacks.resize(2);  // SC1 (outlier ahead) and SC2 (clock reset)
  const std::string in = dir.ipc("in"), out = dir.ipc("out");
  // A long hold timeout: the restart is a pause in the input, and with the default 2 s a candidate
  // whose confirming packets come later than that after the restart would be decided by the
  // timeout (rejected: journalled, so a further re-run decides alike) rather than by them.
  const std::string cfg = writeAttackConfig(
      dir, 2, in, out,
      "journal { directory: \"journal\" segment_bytes: 4096 retain_segments: 1000 }\n"
      "tracker { reorder_timeout_s: 30 idle_flush_s: 600 }\n");  // the kill: tail pending
  // The cut: SC1 up to and including the packet 1 h ahead; SC2 up to its second packet 3 h back.
  auto cutOf = [](const Attack& a, int lastScience) {
    std::size_t cut = 0;
    for (; cut < a.messages.size(); ++cut) {
      const auto& m = a.messages[cut];
      if (m[12] == 0x01 && (((m[2] & 0x3F) << 8) | m[3]) == lastScience) return cut + 1;
    }
    return cut;
  };
  const std::size_t cuts[2] = {cutOf(attacks[0], 30), cutOf(attacks[1], 31)};
  auto a = std::make_unique<ChildProcess>(std::vector<std::string>{staffdBinary(), "--config", cfg},
                                          dir.file("a.out"), dir.file("a.err"));
  test::CollectingSub sub(out);
  ASSERT_TRUE(waitFor([&] { return sub.count("staff.status") > 0; }, 60s))
      << readFile(dir.file("a.err"));
  std::uint64_t sent = 0;
  {
    test::PushClient push(in);
    for (int k = 0; k < 2; ++k)
      for (std::size_t i = 0; i < cuts[k]; ++i, ++sent) push.send(attacks[k].messages[i]);
  }
  // Quiescent: every message counted; 30 packets of each decoded (the held ones are not), all but
  // the NBR kernel's delay (Nkern/2 = 512 samples, caa preset) published and received.
  constexpr std::uint64_t kNbrDelay = 512, kDecoded = 30 * 25;
  auto publishedEnd = [&](int sc) {
    std::uint64_t end = 0;
    for (const auto& p : sub.payloads(topic(sc, "wf.sr2"))) {
      v1::WaveformBlock b;
      if (b.ParseFromString(p))
        end = std::max(
            end, b.header().first_sample_index() + static_cast<std::uint64_t>(b.bx_nt_size()));
    }
    return end;
  };
  ASSERT_TRUE(waitFor(
      [&] {
        const auto p = sub.payloads("staff.status");
        v1::Status s;
        if (p.empty() || !s.ParseFromString(p.back()) || s.messages_offered() < sent) return false;
        for (int sc = 1; sc <= 2; ++sc) {
          const auto* x = scStatus(s, sc);
          if (!x || x->samples_decoded() != kDecoded ||
              x->samples_published() + kNbrDelay != kDecoded ||
              publishedEnd(sc) != x->samples_published())
            return false;
        }
        return true;
      },
      120s))
      << readFile(dir.file("a.err"));
  std::this_thread::sleep_for(300ms);  // the checkpoint is renamed right after the batch is sent
  a->signal(SIGKILL);
  ASSERT_EQ(a->wait(20s), 128 + SIGKILL);

  auto b = std::make_unique<ChildProcess>(std::vector<std::string>{staffdBinary(), "--config", cfg},
                                          dir.file("b.out"), dir.file("b.err"));
  ASSERT_TRUE(waitFor(
      [&] {  // both spacecraft re-primed (their published messages suppressed)
        const std::string log = readFile(dir.file("b.err"));
        const auto first = log.find("re-primed from the journal");
        return first != std::string::npos &&
               log.find("re-primed from the journal", first + 1) != std::string::npos;
      },
      60s))
      << readFile(dir.file("b.err"));
  EXPECT_NE(readFile(dir.file("b.err")).find("continuing run"), std::string::npos);
  {
    test::PushClient push(in);
    for (int k = 0; k < 2; ++k)
      for (std::size_t i = cuts[k]; i < attacks[k].messages.size(); ++i)
        push.send(attacks[k].messages[i]);
  }
  ASSERT_TRUE(waitFor(
      [&] {
        const auto p = sub.payloads("staff.status");
        v1::Status s;
        if (p.empty() || !s.ParseFromString(p.back())) return false;
        for (int k = 0; k < 2; ++k) {
          const auto* x = scStatus(s, attacks[k].sc);
          if (!x || x->samples_decoded() != attacks[k].samples()) return false;
        }
        return true;
      },
      120s))
      << readFile(dir.file("b.err"));
  std::this_thread::sleep_for(500ms);
  b->signal(SIGTERM);  // flushes the kernels' last half windows
  ASSERT_EQ(b->wait(60s), 0) << readFile(dir.file("b.err"));
  std::this_thread::sleep_for(300ms);
  sub.stop();
  const auto all = sub.all();

  std::set<std::string> runIds;
  for (const auto& [t, payloads] : all)
    for (const auto& p : payloads) runIds.insert(test::headerOf(t, p).run_id());
  EXPECT_EQ(runIds.size(), 1u) << "the restart must continue the run";

  for (const auto& att : attacks) {
    SCOPED_TRACE(att.name);
    // The uninterrupted reference: the whole stream through staff calibrate (same front end).
    const std::string file = dir.file(att.name + ".dwp");
    transport::test::writeBytes(file, transport::test::concatenate(att.messages));
    const std::string ref = dir.file(att.name + ".csv");
    ChildProcess cal({STAFF_CLI, "calibrate", file, "--config", cfg, "--sc", std::to_string(att.sc),
                      "--frame", "sr2", "--out", ref, "--quiet"},
                     dir.file("cal.out"), dir.file("cal.err"));
    ASSERT_EQ(cal.wait(120s), 0) << readFile(dir.file("cal.err"));
    const auto rows = test::readCalibrateCsv(ref);
    ASSERT_EQ(rows.size(), att.samples());
    std::uint64_t next = 0;
    double worst = 0.0;
    for (const auto& blk : uniqueSr2(all, att.sc)) {
      for (int i = 0; i < blk.bx_nt_size(); ++i, ++next) {
        ASSERT_LT(next, rows.size());
        const auto& row = rows[next];
        EXPECT_EQ(blk.tt2000_ns(i), row.t) << next;
        EXPECT_EQ(blk.quality(i), row.q) << next;
        const double v[3] = {blk.bx_nt(i), blk.by_nt(i), blk.bz_nt(i)};
        for (int c = 0; c < 3; ++c) {
          if (std::isnan(row.b[c]))
            EXPECT_TRUE(std::isnan(v[c])) << next;
          else
            worst = std::max(worst, std::abs(v[c] - row.b[c]) / std::max(1.0, std::abs(row.b[c])));
        }
      }
    }
    EXPECT_EQ(next, att.samples());
    EXPECT_LE(worst, 1e-9);
    std::printf(
        "journal restart, %s: SR2 samples %llu of %llu, each once; max relative difference to "
        "staff "
        "calibrate %.2e\n",
        att.name.c_str(), static_cast<unsigned long long>(next),
        static_cast<unsigned long long>(att.samples()), worst);
  }
  const std::string log = readFile(dir.file("b.err"));
  EXPECT_EQ(log.find("journal_reprime_short"), std::string::npos) << log;
}

}  // namespace
}  // namespace staff::reliability
