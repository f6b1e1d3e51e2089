// Fault-injection replay (issue 8): a simulated stream with 1% CRC-corrupted packets, 0.5% lost,
// 0.5% duplicated, 0.2% re-ordered, cut packets and garbage between packets, two mode switches, a
// spin-period change, missing sun pulses and an attitude change, through the real staffd process:
// `staffd --replay FILE --speed max` (the file is a FIFO, so the subscriber is in place before the
// first packet) and live over ZeroMQ PUSH. The expected counts come from what was injected and the
// ICD rules (docs/reliability.md explains each):
//   - a CRC-damaged packet followed by a good one is framed and rejected as "crc" (ICD 7, 8);
//   - a duplicate (same APID, count, time) is dropped as "duplicate" (ICD 8);
//   - a science packet overtaken by the next one is re-ordered within the window, not lost;
//   - a cut packet in a file is skipped with the garbage (the reader resynchronises on the next
//     packet, ICD 1); live, a cut message is rejected as "length", a garbage message as "header"
//     (or "length" when shorter than a primary header);
//   - a science packet that never arrives intact is a gap: the next one starts a segment with
//     reason sequence_jump, missing_packets and missing_samples = lost packets x n.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <sstream>

#include "reliability/DaemonHarness.hpp"
#include "reliability/FaultStream.hpp"
#include "telemetry/PacketDecoder.hpp"
#include "telemetry/RawFileReader.hpp"

namespace staff::reliability {
namespace {

using namespace std::chrono_literals;
using transport::test::ChildProcess;
using transport::test::TempDir;

constexpr std::uint64_t kSeed = 20261216;

// What staffd must publish for a faulted stream, derived from the injection alone.
struct Expected {
  struct Sample {
    core::Tt2000Ns time;
    core::QualityFlags badInput;
  };
  std::vector<Sample> samples;  // by sample index
  struct Gap {
    std::string reason;
    std::optional<std::int64_t> missingSamples;
    std::optional<int> missingPackets;
  };
  std::vector<Gap> gaps;                         // in stream order
  std::vector<std::string> segmentStartReasons;  // in stream order
  std::vector<std::uint64_t> segmentSamples;     // samples per segment
  std::vector<std::uint64_t> segmentFirst;       // first sample index per segment
  std::vector<core::BitRate> segmentRate;
  std::vector<core::Tt2000Ns> segmentEndNs;  // time of each segment's last sample
  std::vector<std::size_t> segmentOfSample;  // by sample index
  std::uint64_t missingSamples = 0;
  core::Tt2000Ns firstAttitudeNs = 0;
  core::Tt2000Ns lastPulseNs = 0;  // the last sun pulse that arrives intact
  core::Tt2000Ns firstPulseNs = std::numeric_limits<core::Tt2000Ns>::max();
  std::vector<core::Tt2000Ns> pulsesNs;  // the sun pulses that arrive intact, in time order
};

Expected expectedOutput(const FaultedStream& f, const StreamPlan& plan) {
  Expected e;
  telemetry::PacketDecoder dec(telemetry::ApidMap::defaults());
  std::map<int, std::size_t> delivered;  // science index -> clean position
  for (std::size_t i = 0; i < f.clean.size(); ++i) {
    const Fault k = f.fault[i];
    const bool arrives = k != Fault::kLost && k != Fault::kCrc && k != Fault::kTruncated;
    if (f.clean[i].type == PacketType::kScience && arrives) delivered[f.clean[i].science] = i;
    if (f.clean[i].type == PacketType::kSunPulse && arrives) {
      EXPECT_TRUE(dec.decode(f.clean[i].bytes).ok);
      e.lastPulseNs = std::max(e.lastPulseNs, dec.sunPulse().time);
      e.firstPulseNs = std::min(e.firstPulseNs, dec.sunPulse().time);
      e.pulsesNs.push_back(dec.sunPulse().time);
    }
  }
  std::sort(e.pulsesNs.begin(), e.pulsesNs.end());
  int previous = -1;
  core::BitRate previousRate = core::BitRate::kNbr;
  for (const auto& [sci, pos] : delivered) {
    const StreamPacket& p = f.clean[pos];
    const bool first = previous < 0;
    const bool hole = !first && sci != previous + 1;
    const bool rateChange = !first && p.rate != previousRate;
    if (first || hole || rateChange) {
      if (first) {
        e.segmentStartReasons.push_back("first");
      } else if (rateChange) {
        EXPECT_FALSE(hole) << "the injector keeps faults away from mode switches";
        e.segmentStartReasons.push_back("rate_change");
        // Times follow on, nothing is missing: a seamless rate change is a segment start and a
        // MODE_CHANGE, not a GAP (docs/topics.md).
      } else {
        const int lost = sci - previous - 1;
        e.segmentStartReasons.push_back("sequence_jump");
        e.gaps.push_back({"sequence_jump", static_cast<std::int64_t>(lost) * p.n, lost});
        e.missingSamples += static_cast<std::uint64_t>(lost * p.n);
      }
      e.segmentSamples.push_back(0);
      e.segmentFirst.push_back(e.samples.size());
      e.segmentRate.push_back(p.rate);
      e.segmentEndNs.push_back(0);
    }
    EXPECT_TRUE(dec.decode(p.bytes).ok);
    const core::SampleClock clock(dec.science().t0, core::sampleRateHz(p.rate));
    for (int k = 0; k < p.n; ++k) {
      e.samples.push_back({clock.timeNs(k), p.badInput[static_cast<std::size_t>(k)]});
      e.segmentOfSample.push_back(e.segmentSamples.size() - 1);
    }
    e.segmentEndNs.back() = clock.timeNs(p.n - 1);
    e.segmentSamples.back() += static_cast<std::uint64_t>(p.n);
    previous = sci;
    previousRate = p.rate;
  }
  e.firstAttitudeNs =
      plan.t0 + static_cast<std::int64_t>(std::llround(plan.attitudes.front()[0] * 1e9));
  return e;
}

struct RunResult {
  std::map<std::string, std::vector<std::string>> byTopic;
  std::string log;
  std::string metrics;  // live: /metrics once every message was counted
};

// staffd --replay FIFO --speed max: the subscriber sees the first status before any packet is
// written.
RunResult runReplay(const FaultedStream& f) {
  TempDir dir;
  const std::string fifo = dir.file("in.fifo");
  EXPECT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string out = dir.ipc("out");
  const std::string cfg =
      writeConfig(dir, dir.ipc("unused"), out, "send_high_water_mark: 0 linger_s: 30");
  ChildProcess staffd({kStaffd, "--replay", fifo, "--speed", "max", "--config", cfg},
                      dir.file("staffd.out"), dir.file("staffd.err"));
  Subscriber sub(out);
  RunResult r;
  int fd = -1;
  // The daemon opens the FIFO for reading in its constructor; until then O_NONBLOCK gives ENXIO.
  transport::test::waitFor(
      [&] {
        fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
        return fd >= 0 || !staffd.running();
      },
      60s);
  if (fd < 0) {
    ADD_FAILURE() << "staffd did not open the replay FIFO\n"
                  << transport::test::readFile(dir.file("staffd.err"));
    return r;
  }
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
  EXPECT_TRUE(transport::test::waitFor([&] { return sub.count("staff.status") > 0; }, 60s))
      << transport::test::readFile(dir.file("staffd.err"));
  std::size_t done = 0;
  while (done < f.file.size()) {
    const ssize_t n = ::write(fd, f.file.data() + done, f.file.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    done += static_cast<std::size_t>(n);
  }
  EXPECT_EQ(done, f.file.size());
  ::close(fd);
  EXPECT_EQ(staffd.wait(600s), 0) << transport::test::readFile(dir.file("staffd.err"));
  EXPECT_TRUE(transport::test::waitFor([&] { return sub.sawFinalStatus(); }, 60s));
  r.byTopic = sub.take();
  r.log = transport::test::readFile(dir.file("staffd.err"));
  return r;
}

// staffd with a live PULL input: every element of f.messages is one ZeroMQ message. Once the daemon
// has counted every message (status messages_offered), SIGTERM: it flushes and publishes all.
RunResult runLive(const FaultedStream& f) {
  TempDir dir;
  const std::string in = dir.ipc("in"), out = dir.ipc("out");
  const std::string cfg =
      writeConfig(dir, in, out, "send_high_water_mark: 0 queue_messages: 1000000 linger_s: 30");
  ChildProcess staffd({kStaffd, "--config", cfg}, dir.file("staffd.out"), dir.file("staffd.err"));
  Subscriber sub(out);
  RunResult r;
  EXPECT_TRUE(transport::test::waitFor([&] { return sub.count("staff.status") > 0; }, 60s))
      << transport::test::readFile(dir.file("staffd.err"));
  // The sender stays connected until the daemon has counted every message. Closing it earlier can
  // lose messages: observed here (2 runs in 12) as the last 67 messages never reaching staffd
  // although zmq_ctx_term returned at once with ZMQ_LINGER 60 s. libzmq drops what its receiving
  // engine had read but not yet queued when the peer goes away while staffd's input pipe is at
  // its high-water mark; nothing counts it (docs/reliability.md, "Limits").
  void* ctx = zmq_ctx_new();
  void* push = zmq_socket(ctx, ZMQ_PUSH);
  zmq_connect(push, in.c_str());
  for (const auto& m : f.messages)
    EXPECT_EQ(zmq_send(push, m.data(), m.size(), 0), static_cast<int>(m.size()));
  const std::uint64_t sent = f.messages.size();
  EXPECT_TRUE(transport::test::waitFor(
      [&] {
        v1::Status s;
        return s.ParseFromString(sub.last("staff.status")) && s.messages_offered() >= sent;
      },
      300s))
      << "the daemon did not count every message sent: " <<
      [&] {
        v1::Status s;
        s.ParseFromString(sub.last("staff.status"));
        return s.DebugString();
      }()
      << transport::test::readFile(dir.file("staffd.err"));
  const int linger = 0;
  zmq_setsockopt(push, ZMQ_LINGER, &linger, sizeof linger);
  zmq_close(push);
  zmq_ctx_term(ctx);
  const std::uint16_t port = loggedMetricsPort(transport::test::readFile(dir.file("staffd.err")));
  EXPECT_NE(port, 0);
  r.metrics = transport::test::httpGet(port, "/metrics").body;
  staffd.signal(SIGTERM);
  EXPECT_EQ(staffd.wait(600s), 0) << transport::test::readFile(dir.file("staffd.err"));
  EXPECT_TRUE(transport::test::waitFor([&] { return sub.sawFinalStatus(); }, 60s));
  r.byTopic = sub.take();
  r.log += transport::test::readFile(dir.file("staffd.err"));
  return r;
}

void expectContiguousSequences(const std::map<std::string, std::vector<std::string>>& byTopic) {
  for (const auto& [topic, payloads] : byTopic) {
    std::uint64_t expected = 0;
    for (const auto& p : payloads) {
      const v1::Header h = headerOf(topic, p);
      if (topic == "staff.status" && h.sequence() + 1 == expected)
        continue;  // a late-joiner re-send
      EXPECT_EQ(h.sequence(), expected) << topic << ": a message is missing or repeated";
      expected = h.sequence() + 1;
    }
  }
}

// Every assertion on one run's output; `rejected` holds the expected rejections by reason.
// `rejected`: the rejections expected, by reason; `unattributed`: reasons whose packets carry no
// readable APID, so that no spacecraft's event topic can report them (the counters still do).
void checkRun(const RunResult& r, const FaultedStream& f, const Expected& e,
              const std::map<std::string, std::uint64_t>& rejected, std::uint64_t expectedOffered,
              const std::set<std::string>& unattributed = {}) {
  ASSERT_TRUE(r.byTopic.count("staff.sc1.wf.sr2")) << r.log;
  expectContiguousSequences(r.byTopic);

  // Counters: the last status, sent after everything else.
  v1::Status last;
  ASSERT_TRUE(last.ParseFromString(r.byTopic.at("staff.status").back()));
  EXPECT_TRUE(last.input_done());
  EXPECT_EQ(last.messages_offered(), expectedOffered);
  std::uint64_t rejectedTotal = 0;
  for (const auto& [reason, n] : last.rejected_by_reason()) {
    const auto it = rejected.find(reason);
    EXPECT_EQ(n, it == rejected.end() ? 0u : it->second) << "rejected_by_reason[" << reason << "]";
    rejectedTotal += n;
  }
  for (const auto& [reason, n] : rejected)
    EXPECT_TRUE(last.rejected_by_reason().count(reason)) << reason;
  if (!r.metrics.empty()) {  // the Prometheus counters say the same
    for (const auto& [reason, n] : last.rejected_by_reason()) {
      EXPECT_EQ(scrapeSum(r.metrics, "staff_packets_rejected_total", "reason=\"" + reason + "\""),
                static_cast<double>(n))
          << "staff_packets_rejected_total{reason=\"" << reason << "\"}";
    }
    EXPECT_EQ(scrapeSum(r.metrics, "staff_samples_decoded_total"),
              static_cast<double>(e.samples.size()));
    EXPECT_EQ(scrapeSum(r.metrics, "staff_missing_samples_total"),
              static_cast<double>(e.missingSamples));
    EXPECT_EQ(scrapeSum(r.metrics, "staff_segments_total"),
              static_cast<double>(e.segmentSamples.size()));
  }
  EXPECT_EQ(last.packets_rejected(), rejectedTotal);
  ASSERT_EQ(last.spacecraft_size(), 1);
  const auto& sc = last.spacecraft(0);
  EXPECT_EQ(sc.samples_decoded(), e.samples.size());
  EXPECT_EQ(sc.samples_published(), e.samples.size());
  EXPECT_EQ(sc.segments(), e.segmentSamples.size());
  EXPECT_EQ(sc.missing_samples(), e.missingSamples);
  EXPECT_TRUE(last.publish_dropped_by_topic().empty());

  // SR2: every valid sample exactly once, in index order, at its own time, with its input flags.
  const auto sr2 = parseAll<v1::WaveformBlock>(r.byTopic.at("staff.sc1.wf.sr2"));
  std::vector<core::QualityFlags> quality;
  std::vector<std::uint32_t> segmentOf;
  constexpr core::QualityFlags kInputBits =
      core::kSlewLimited | core::kAdcSaturated | core::kSlewLimitedX | core::kSlewLimitedY |
      core::kSlewLimitedZ | core::kAdcSaturatedX | core::kAdcSaturatedY | core::kAdcSaturatedZ;
  std::uint64_t timeMismatches = 0, flagMismatches = 0, extrapolatedBeforeLastPulse = 0;
  constexpr std::int64_t kExtrapolationAtEndNs = 4'300'000'000 + 1'000'000'000;
  for (const auto& b : sr2) {
    ASSERT_EQ(b.header().first_sample_index(), quality.size())
        << "SR2 sample indices must be contiguous";
    for (int i = 0; i < b.tt2000_ns_size(); ++i) {
      const std::size_t idx = quality.size();
      ASSERT_LT(idx, e.samples.size()) << "more samples published than were valid";
      timeMismatches += b.tt2000_ns(i) != e.samples[idx].time;
      flagMismatches += (b.quality(i) & kInputBits) != e.samples[idx].badInput;
      if (e.samples[idx].badInput) {
        EXPECT_TRUE(b.quality(i) & core::kFlaggedInWindow) << idx;
      }
      EXPECT_EQ((b.quality(i) & core::kAttitudeMissing) != 0, b.tt2000_ns(i) < e.firstAttitudeNs)
          << idx;
      EXPECT_FALSE(b.quality(i) & core::kSpinPhaseSuspect) << idx;
      // Extrapolated: every sample after the last pulse (and before the first); between them, only
      // samples output before the next pulse had arrived, which happens at a segment's end (the
      // flush is immediate, a pulse comes up to one spin plus one packet later).
      if (b.tt2000_ns(i) > e.lastPulseNs || b.tt2000_ns(i) < e.firstPulseNs) {
        EXPECT_TRUE(b.quality(i) & core::kSpinPhaseExtrapolated) << idx;
      } else if (b.quality(i) & core::kSpinPhaseExtrapolated) {
        // A sample is output once the sample Nkern/2 later has arrived (or at its segment's end):
        // by then every pulse up to that time is known, so the next pulse must be later than that.
        const core::Tt2000Ns t = b.tt2000_ns(i);
        const auto next = std::upper_bound(e.pulsesNs.begin(), e.pulsesNs.end(), t);
        const bool nearEnd = e.segmentEndNs[e.segmentOfSample[idx]] - t <= kExtrapolationAtEndNs;
        const std::int64_t delayNs =
            b.header().rate() == v1::NBR ? 1024 / 2 * 40'000'000LL : 4096 / 2 * 2'222'222LL;
        EXPECT_TRUE(nearEnd || *next - t > delayNs)
            << idx << ": extrapolated although the next pulse came "
            << static_cast<double>(*next - t) * 1e-9 << " s later";
        ++extrapolatedBeforeLastPulse;
      }
      quality.push_back(b.quality(i));
      segmentOf.push_back(b.segment());
    }
  }
  EXPECT_EQ(quality.size(), e.samples.size());
  EXPECT_EQ(timeMismatches, 0u);
  EXPECT_EQ(flagMismatches, 0u);
  std::printf("samples extrapolated between the first and the last pulse: %llu\n",
              static_cast<unsigned long long>(extrapolatedBeforeLastPulse));
  std::uint64_t badInputSamples = 0;
  for (const auto& s : e.samples) badInputSamples += s.badInput != 0;
  EXPECT_GT(badInputSamples, 0u);  // the scenario has slew-limited and saturated samples

  // Segments: first and last sample of each carry EDGE; samples a kernel length from both ends do
  // not.
  for (std::size_t s = 0; s < e.segmentSamples.size() && quality.size() == e.samples.size(); ++s) {
    const std::uint64_t first = e.segmentFirst[s], len = e.segmentSamples[s];
    const std::uint64_t nkern = e.segmentRate[s] == core::BitRate::kNbr ? 1024 : 4096;
    EXPECT_TRUE(quality[first] & core::kEdge) << "segment " << s;
    EXPECT_TRUE(quality[first + len - 1] & core::kEdge) << "segment " << s;
    for (std::uint64_t i = first + nkern; i + nkern < first + len; ++i)
      ASSERT_FALSE(quality[i] & core::kEdge) << i;
    for (std::uint64_t i = first; i < first + len; ++i)
      ASSERT_EQ(segmentOf[i], segmentOf[first]) << i;
  }

  // GSE: exactly the samples with an attitude and a spin model, each once.
  std::uint64_t expectedGse = 0;
  for (const auto q : quality)
    expectedGse += (q & (core::kAttitudeMissing | core::kNoSpinModel)) ? 0 : 1;
  std::uint64_t gse = 0, nextGse = 0;
  for (const auto& b : parseAll<v1::WaveformBlock>(r.byTopic.at("staff.sc1.wf.gse"))) {
    EXPECT_GE(b.header().first_sample_index(), nextGse);
    for (int i = 0; i < b.quality_size(); ++i) {
      const std::uint64_t idx = b.header().first_sample_index() + static_cast<std::uint64_t>(i);
      ASSERT_LT(idx, quality.size());
      EXPECT_EQ(b.quality(i), quality[idx]);
    }
    gse += static_cast<std::uint64_t>(b.bx_nt_size());
    nextGse = b.header().first_sample_index() + static_cast<std::uint64_t>(b.bx_nt_size());
  }
  EXPECT_EQ(gse, expectedGse);
  EXPECT_LT(expectedGse, e.samples.size());  // the first 50 s have no attitude

  // Events.
  std::vector<Expected::Gap> gaps;
  std::vector<std::string> starts;
  std::vector<std::uint64_t> ends;
  std::map<v1::EventKind, int> kinds;
  std::map<std::string, std::vector<std::uint64_t>> rejectionCounts;
  std::vector<std::pair<double, double>> attitudes;
  for (const auto& ev : parseAll<v1::Event>(r.byTopic.at("staff.sc1.event"))) {
    kinds[ev.kind()]++;
    if (ev.kind() == v1::SEGMENT_START) starts.push_back(ev.reason());
    if (ev.kind() == v1::SEGMENT_END) ends.push_back(ev.samples());
    if (ev.kind() == v1::GAP) {
      gaps.push_back(
          {ev.reason(),
           ev.has_missing_samples() ? std::optional<std::int64_t>(ev.missing_samples())
                                    : std::nullopt,
           ev.has_missing_packets() ? std::optional<int>(ev.missing_packets()) : std::nullopt});
    }
    if (ev.kind() == v1::PACKET_REJECTED) rejectionCounts[ev.reason()].push_back(ev.count());
    if (ev.kind() == v1::ATTITUDE_UPDATE) attitudes.emplace_back(ev.ra_deg(), ev.dec_deg());
  }
  EXPECT_EQ(starts, e.segmentStartReasons);
  EXPECT_EQ(ends, e.segmentSamples);
  ASSERT_EQ(gaps.size(), e.gaps.size());
  for (std::size_t i = 0; i < gaps.size(); ++i) {
    EXPECT_EQ(gaps[i].reason, e.gaps[i].reason) << "gap " << i;
    EXPECT_EQ(gaps[i].missingSamples, e.gaps[i].missingSamples) << "gap " << i;
    EXPECT_EQ(gaps[i].missingPackets, e.gaps[i].missingPackets) << "gap " << i;
  }
  EXPECT_EQ(kinds[v1::MODE_CHANGE], 2);
  EXPECT_EQ(kinds[v1::SPIN_MODEL_START], 1);
  EXPECT_EQ(kinds[v1::SUN_PULSE_REJECTED],
            0);  // the period change and missing pulses fit the model
  EXPECT_EQ(attitudes, (std::vector<std::pair<double, double>>{{270.0, 66.0}, {268.0, 64.0}}));
  // Rejection events are coalesced (at most one a second per reason); each carries the running
  // count.
  for (const auto& [reason, n] : rejected) {
    if (n == 0 || unattributed.count(reason)) continue;
    ASSERT_TRUE(rejectionCounts.count(reason)) << "no PACKET_REJECTED event for " << reason;
    const auto& c = rejectionCounts.at(reason);
    EXPECT_EQ(c.front(), 1u) << reason;
    EXPECT_TRUE(std::is_sorted(c.begin(), c.end())) << reason;
    EXPECT_LE(c.back(), n) << reason;
  }
  for (const auto& [reason, c] : rejectionCounts)
    EXPECT_TRUE(rejected.count(reason)) << "unexpected rejection " << reason;

  // Spin period: the DC field reports the old period first and the new one last.
  const auto dc = parseAll<v1::DcField>(r.byTopic.at("staff.sc1.dc.sr2"));
  ASSERT_GT(dc.size(), 100u);
  EXPECT_NEAR(dc.front().spin_period_s(), 4.0, 1e-3);
  EXPECT_NEAR(dc.back().spin_period_s(), 4.3, 1e-3);
  (void)f;
}

class FaultInjection : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    plan_ = new StreamPlan();
    stream_ = new FaultedStream(injectFaults(makeCleanStream(*plan_), FaultRates{}, kSeed));
    expected_ = new Expected(expectedOutput(*stream_, *plan_));
  }
  static void TearDownTestSuite() {
    delete expected_;
    delete stream_;
    delete plan_;
  }
  static StreamPlan* plan_;
  static FaultedStream* stream_;
  static Expected* expected_;
};
StreamPlan* FaultInjection::plan_ = nullptr;
FaultedStream* FaultInjection::stream_ = nullptr;
Expected* FaultInjection::expected_ = nullptr;

TEST_F(FaultInjection, TheInjectorDidWhatTheRatesSay) {
  const FaultedStream& f = *stream_;
  const double m = static_cast<double>(f.clean.size());
  EXPECT_EQ(f.injected.at(Fault::kCrc), std::lround(0.01 * m));
  EXPECT_EQ(f.injected.at(Fault::kLost), std::lround(0.005 * m));
  EXPECT_EQ(f.injected.at(Fault::kDuplicate), std::lround(0.005 * m));
  EXPECT_EQ(f.injected.at(Fault::kReorderFirst), std::lround(0.002 * m));
  EXPECT_EQ(f.injected.at(Fault::kTruncated), 6);
  EXPECT_GT(f.garbageOctets, 0u);
  // The raw file reader in-process frames exactly the packets the injection says it must: cut
  // packets and garbage are skipped octets, everything else is a candidate.
  std::istringstream in(std::string(f.file.begin(), f.file.end()));
  telemetry::RawFileReader reader(in);
  std::span<const std::uint8_t> p;
  std::uint64_t offset = 0, candidates = 0;
  while (reader.next(p, offset)) ++candidates;
  const std::uint64_t offered = f.clean.size() - f.injected.at(Fault::kLost) -
                                f.injected.at(Fault::kTruncated) + f.injected.at(Fault::kDuplicate);
  EXPECT_EQ(candidates, offered);
  EXPECT_EQ(reader.stats().skippedBytes, f.garbageOctets + f.truncatedOctets);
  EXPECT_EQ(reader.stats().truncatedTailBytes, 0u);
  std::printf(
      "stream: %zu packets (%zu samples valid), injected: %d crc, %d lost, %d duplicated, %d "
      "re-ordered pairs, "
      "%d cut (%llu octets), %d garbage runs (%llu octets); expected %zu gaps, %llu missing "
      "samples\n",
      f.clean.size(), expected_->samples.size(), f.injected.at(Fault::kCrc),
      f.injected.at(Fault::kLost), f.injected.at(Fault::kDuplicate),
      f.injected.at(Fault::kReorderFirst), f.injected.at(Fault::kTruncated),
      static_cast<unsigned long long>(f.truncatedOctets), FaultRates{}.garbageRuns,
      static_cast<unsigned long long>(f.garbageOctets), expected_->gaps.size(),
      static_cast<unsigned long long>(expected_->missingSamples));
}

TEST_F(FaultInjection, ReplayOfAFaultedFileReportsExactlyWhatWasInjected) {
  const FaultedStream& f = *stream_;
  const RunResult r = runReplay(f);
  const std::uint64_t offered = f.clean.size() - f.injected.at(Fault::kLost) -
                                f.injected.at(Fault::kTruncated) + f.injected.at(Fault::kDuplicate);
  checkRun(r, f, *expected_,
           {{"crc", f.injected.at(Fault::kCrc)}, {"duplicate", f.injected.at(Fault::kDuplicate)}},
           offered);
  EXPECT_NE(r.log.find("stopped cleanly"), std::string::npos) << r.log;
}

TEST_F(FaultInjection, LiveStreamOverZeroMqReportsExactlyWhatWasInjected) {
  const FaultedStream& f = *stream_;
  const RunResult r = runLive(f);
  ASSERT_FALSE(r.metrics.empty());
  const int garbage = FaultRates{}.garbageRuns;
  // Live framing is one packet per message: a cut packet is a message shorter than its length
  // field ("length"); a garbage message has no valid primary header ("header"), or is shorter
  // than one ("length"). Garbage names no APID: no PACKET_REJECTED event on staff.sc1.event for
  // "header" (a short garbage message is also "length", which cut packets of SC1 report).
  checkRun(r, f, *expected_,
           {{"crc", f.injected.at(Fault::kCrc)},
            {"duplicate", f.injected.at(Fault::kDuplicate)},
            {"length", f.injected.at(Fault::kTruncated) + f.garbageMessagesShort},
            {"header", garbage - f.garbageMessagesShort}},
           f.messages.size(), {"header"});
}

}  // namespace
}  // namespace staff::reliability
