// staffd composition.
#include "daemon/Daemon.hpp"

#include <malloc.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <latch>
#include <mutex>
#include <random>
#include <variant>

#include "calibration/Fft.hpp"
#include "calibration/TransferFunctionSet.hpp"
#include "pipeline/SpacecraftPipeline.hpp"
#include "staff/v1/messages.pb.h"
#include "telemetry/PacketDecoder.hpp"
#include "telemetry/RawFileReader.hpp"
#include "telemetry/TelemetryFrontEnd.hpp"
#include "daemon/BoundedQueue.hpp"
#include "telemetry/RawInputCheck.hpp"
#include "config/DaemonCalibrations.hpp"
#include "journal/FileReplaySource.hpp"
#include "journal/InputJournal.hpp"
#include "ops/Log.hpp"
#include "daemon/MessageBuilder.hpp"
#include "ops/Metrics.hpp"
#include "ops/SystemdNotify.hpp"
#include "net/Publisher.hpp"
#include "daemon/TopicSequencer.hpp"
#include "config/Topics.hpp"
#include "net/ZmqPacketSource.hpp"
// Replay control (issue 16 item 4): the control socket and the replay's controller.
#include "daemon/ControlService.hpp"
#include "journal/ReplayController.hpp"
#include "net/ControlServer.hpp"

namespace staff::transport {
namespace {

using SteadyClock = std::chrono::steady_clock;

double unixNowS() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

using calibration::hex64;

std::string randomRunId() {
  std::random_device rd;
  const std::uint64_t v = (static_cast<std::uint64_t>(rd()) << 32) ^ rd();
  return hex64(v);
}

// Where a raw packet comes from: the live input, the journal being re-run at a restart, a
// journal marker of a front-end hold-timeout or idle flush (no bytes), a packet the input thread
// rejected itself (no bytes: only the verdict travels, see Daemon::Impl::inputLoop), or the end
// of the journal re-run (no bytes).
// kSeek: a replay seek was applied before the next packet (replay control: the front end and the
// pipelines start a new segment there).
enum class Origin : std::uint8_t { kLive, kJournal, kFlushMarker, kRejected, kJournalEnd, kSeek };

struct RawPacket {
  std::vector<std::uint8_t> bytes;
  SteadyClock::time_point arrival;
  Origin origin = Origin::kLive;
  telemetry::RejectReason reason = telemetry::RejectReason::kCrc;  // kRejected: why
  std::uint16_t apid = 0;                                          // kRejected: when readable
  int idleSpacecraft =
      0;  // kFlushMarker: 0 a hold-timeout flush, else this spacecraft's idle flush
};

// What a queued item costs against the octet bounds (queues.ingest_bytes, bytes_per_spacecraft):
// the octets it holds plus its bookkeeping (the item itself and its slot in the queue's deque).
constexpr std::size_t kQueueItemOverhead = 128;
std::size_t rawPacketBytes(std::size_t packetOctets) {
  return packetOctets + kQueueItemOverhead;
}
// A decoded science packet of n vector samples: 3 x 16-bit counts and a 32-bit flag word each.
std::size_t scienceItemBytes(std::size_t n) {
  return n * (3 * sizeof(std::uint16_t) + sizeof(core::QualityFlags)) +
         sizeof(telemetry::TrackedScience) + kQueueItemOverhead;
}
// The octets a raw packet of this APID map entry occupies once decoded, from its n field (ICD 4:
// octets 17-18 of a science packet), before decoding it.
std::size_t decodedBytesEstimate(std::span<const std::uint8_t> p, telemetry::PacketKind kind) {
  if (kind == telemetry::PacketKind::kScience && p.size() >= 19)
    return scienceItemBytes(static_cast<std::size_t>((p[17] << 8) | p[18]));
  return kQueueItemOverhead + sizeof(telemetry::FrontEndItem);
}
// The APID of a packet whose primary header is there, else 0 (a drop's or rejection's sc label).
std::uint16_t apidOf(std::span<const std::uint8_t> p) {
  return p.size() >= telemetry::kPrimaryHeaderSize ? telemetry::parsePrimaryHeader(p.data()).apid
                                                   : 0;
}

// Memory back to the system after a burst (docs/operations.md, "Memory"): glibc keeps freed
// memory in its arenas; once the queues held at least this much and are down to a quarter of it,
// the status thread calls malloc_trim.
constexpr std::size_t kTrimAfterQueueBytes = 4u << 20;

double residentBytes() {
  std::ifstream statm("/proc/self/statm");
  double pages = 0, resident = 0;
  if (!(statm >> pages >> resident)) return 0.0;
  return resident * static_cast<double>(::sysconf(_SC_PAGESIZE));
}

// A rejected packet's reason, for the spacecraft's event topic (coalesced: at most one a second).
struct RejectionNotice {
  std::string reason;
  std::uint32_t apid = 0;
  std::uint64_t count = 0;
};

// Every item of the journal re-run is in a worker's queue before this one: the re-run must have
// reproduced at least the messages the checkpoint says were published.
struct JournalEnd {};

// Live: the spacecraft's science input was silent for tracker.idle_flush_s; its segment ends here
// (after the items its front end released on the idle flush).
struct IdleFlush {};

// Replay control: a seek; the segment ends here and the spin model and attitude start afresh
// (SpacecraftPipeline::seek), after the items the front end released at the seek.
struct Seek {};

struct WorkItem {
  std::variant<telemetry::FrontEndItem, RejectionNotice, JournalEnd, IdleFlush, Seek> what;
  SteadyClock::time_point arrival;
  bool fromJournal = false;  // released while re-running the journal (restart re-prime)
};

std::size_t workItemBytes(const WorkItem& w) {
  if (const auto* fe = std::get_if<telemetry::FrontEndItem>(&w.what))
    if (const auto* t = std::get_if<telemetry::TrackedScience>(fe))
      return scienceItemBytes(t->packet.n);
  return kQueueItemOverhead + sizeof(WorkItem);
}

// header.sequence of a message already serialised, replaced (re-prime: the scratch numbering of
// the replayed output is replaced by the run's own, docs/journal.md).
template <class M>
void restampAs(OutgoingMessage& m, std::uint64_t sequence) {
  M msg;
  if (!msg.ParseFromString(m.payload)) return;
  msg.mutable_header()->set_sequence(sequence);
  m.payload.clear();
  msg.SerializeToString(&m.payload);
  m.sequence = sequence;
}

void restamp(OutgoingMessage& m, std::uint64_t sequence) {
  if (m.topic.ends_with(".wf.sr2") || m.topic.ends_with(".wf.gse")) restampAs<v1::WaveformBlock>(m, sequence);
  else if (m.topic.ends_with(".dc.sr2")) restampAs<v1::DcField>(m, sequence);
  else if (m.topic.ends_with(".spectra.sr2")) restampAs<v1::Spectrum>(m, sequence);
  else if (m.topic.ends_with(".event")) restampAs<v1::Event>(m, sequence);
}

// Queue bounds in replay mode (see the Daemon constructor): raw packets between the reader and the
// decoder, and decoded items per spacecraft (an HBR FFT block is about 27 one-second packets).
constexpr std::size_t kReplayRawQueuePackets = 512;
constexpr std::size_t kReplayWorkQueueItems = 64;
// Replay's bound on the publisher queue and on each subscriber's ZeroMQ queue, in messages.
constexpr int kReplayQueueMessages = 256;
// Pipeline output handed to the message builder at a time (SpacecraftPipeline::setOutputChunk).
constexpr std::size_t kOutputChunkSamples = 2048;
// Live: how long a worker's queue stays empty before it prepares the next packet's block. Longer
// than a burst of the spacecraft's packets of one second (p99 under 4 ms with four spacecraft on two
// cores, docs/performance.md), far shorter than the one-second packets of the simulated streams.
constexpr auto kIdlePrepareDelay = std::chrono::milliseconds(20);
// --replay: a progress line (packets, skipped octets) at most this often.
constexpr auto kReplayProgressEvery = std::chrono::seconds(2);

int itemSpacecraft(const telemetry::FrontEndItem& item) {
  return std::visit(
      [](const auto& x) -> int {
        if constexpr (std::is_same_v<std::decay_t<decltype(x)>, telemetry::TrackedScience>) return x.packet.spacecraft;
        else return x.spacecraft;
      },
      item);
}

// Per-spacecraft counters shared between the decode thread, the worker and the status thread.
struct ScCounters {
  std::atomic<std::uint64_t> decoded{0}, published{0}, segments{0}, missing{0}, queueDropped{0},
      timeSteps{0};
  std::atomic<double> spinPeriod{std::nan("")}, bPerp{std::nan("")};
  std::atomic<std::int64_t> lastPacketTt2000{0};
  std::atomic<int> rate{-1};
};

}  // namespace

struct Daemon::Impl {
  DaemonOptions opt;
  bool replay = false;
  std::string runId = randomRunId();
  std::string calibrationId;                           // combined, for staff_build_info
  std::map<int, pipeline::RateCalibrations> calibrations;
  std::map<int, std::pair<std::string, std::string>> calibrationIds;  // sc -> (nbr, hbr)
  std::unique_ptr<Metrics> metrics;
  std::unique_ptr<Logger> log;
  static constexpr std::chrono::seconds kWarnEvery{10};  // rate limit of repetitive warnings
  std::unique_ptr<Publisher> publisher;
  std::vector<std::unique_ptr<PacketSource>> sources;
  std::vector<std::string> inputEndpoints;
  TopicSequencer sequencer;
  std::unique_ptr<InputJournal> journal;        // live mode with journal.directory only
  std::map<int, std::uint64_t> reprimeUntil;    // restart: deterministic messages already published
  bool recovering = false;                      // this start continues a run from the journal
  std::string newRunReason;                     // journal, new run: why (the RUN_START event)
  std::atomic<bool> journalFailureReported{false};
  FileReplaySource* replaySource = nullptr;     // --replay: the source (owned by `sources`)
  // Replay control (issue 16 item 4, docs/operations.md "Replay control"): the replay's
  // controller (--replay only) and the control socket (control.endpoint only; its own thread).
  std::unique_ptr<ReplayController> replayControl;
  std::unique_ptr<ControlServer> controlServer;
  std::mutex failureMu;                         // guards failureText
  std::string failureText;                      // why run() returns 1

  BoundedQueue<RawPacket> raw{65536};                           // octet bound: queues.ingest_bytes
  std::map<int, std::unique_ptr<BoundedQueue<WorkItem>>> work;  // per configured spacecraft
  std::map<int, std::unique_ptr<ScCounters>> counters;

  std::atomic<bool> stopping{false};
  std::atomic<bool> inputDone{false};
  std::atomic<bool> pipelinesReady{false};  // every worker has prepared its pipeline (run())
  std::atomic<std::uint64_t> rawDropped{0}, unconfigured{0};
  std::size_t trimPeakBytes =
      0;  // status thread: the queues' largest total since the last malloc_trim
  std::mutex frontEndMu;                      // guards frontEndSnapshot
  telemetry::FrontEndCounters frontEndSnapshot;
  SteadyClock::time_point started = SteadyClock::now();

  std::vector<std::thread> inputThreads;
  std::thread decodeThread, statusThread;
  std::vector<std::thread> workers;
  std::mutex statusMu;
  std::condition_variable statusCv;
  std::latch* workersPrepared = nullptr;  // run()'s: counted down by each worker once its pipeline is built
  SystemdNotifier notifier;               // Type=notify: READY, STOPPING, WATCHDOG, STATUS
  std::atomic<bool> stoppingNotified{false};

  // systemd's STATUS= line (`systemctl status staffd`): packets accepted and rejected, then each
  // spacecraft's rate and samples decoded and published.
  std::string statusLine() {
    telemetry::FrontEndCounters fc;
    {
      std::lock_guard lock(frontEndMu);
      fc = frontEndSnapshot;
    }
    std::uint64_t accepted = 0;
    for (const auto a : fc.accepted) accepted += a;
    std::string line = std::string(replay ? "replay" : "live") + ": " + std::to_string(accepted) +
                       " packets, " + std::to_string(fc.rejectedTotal()) + " rejected";
    for (const auto& [sc, c] : counters) {
      line += "; sc" + std::to_string(sc) + " ";
      const int rate = c->rate.load();
      if (rate < 0) {
        line += "no data";
        continue;
      }
      line += std::string(static_cast<core::BitRate>(rate) == core::BitRate::kHbr ? "HBR" : "NBR") +
              " " + std::to_string(c->decoded.load()) + " decoded " +
              std::to_string(c->published.load()) + " published";
    }
    return line;
  }
  // STOPPING=1, once: at stop() or at the end of a replay's input, whichever comes first.
  void notifyStopping() {
    if (!stoppingNotified.exchange(true))
      notifier.stopping("stopping: flushing pipelines, publishing");
  }

  // Replay waits for room in the publisher's queue (lossless, its queues are short:
  // kReplayQueueMessages); live never waits. Data and status messages alike.
  bool publishAs(std::string topic, std::string payload, const PublishTag& tag) {
    return replay ? publisher->publishWaiting(std::move(topic), std::move(payload), tag)
                  : publisher->publish(std::move(topic), std::move(payload), tag);
  }
  bool publishMessage(OutgoingMessage&& m, const PublishTag& tag) {
    return publishAs(std::move(m.topic), std::move(m.payload), tag);
  }

  void setFailure(const std::string& why) {
    std::lock_guard lock(failureMu);
    if (failureText.empty()) failureText = why;
  }

  // Runs one thread's body (docs/architecture.md, "Errors"): an exception does not reach
  // std::terminate; it is logged naming the thread (and the spacecraft), becomes the daemon's
  // failure (run() returns 1) and stops the daemon as stop() does, so what was received before it
  // is still published.
  void guarded(const char* thread, int sc, const std::function<void()>& body) noexcept {
    std::string what;
    try {
      body();
      return;
    } catch (const std::exception& e) {
      what = e.what();
    } catch (...) {
      what = "an exception that is not a std::exception";
    }
    try {
      const std::string name = sc > 0 ? std::string(thread) + " sc" + std::to_string(sc) : std::string(thread);
      log->log(LogLevel::kError, "thread_failed",
               {{"thread", thread},
                {"sc", sc},
                {"error", what},
                {"detail", "the daemon stops (exit 1) after publishing what it holds"}});
      setFailure(name + " failed: " + what);
      stopping.store(true);
      for (auto& src : sources) src->stop();
      statusCv.notify_all();
    } catch (...) {
      std::abort();  // not even the report could be made (out of memory)
    }
  }

  // The publisher's sender stopped on a socket error (sticky): logged once, /healthz 503.
  void checkPublisher() {
    const std::string why = publisher->failure();
    if (why.empty() || publisherFailureReported.exchange(true)) return;
    metrics->setUnhealthy("publisher failed: " + why);
    log->log(LogLevel::kError, "publisher_failed",
             {{"run_id", runId}, {"error", why},
              {"detail", "nothing more is published; /healthz reports unhealthy: restart staffd"}});
  }

  // The sticky journal write failure, reported once: the log, the metric and /healthz.
  void checkJournal() {
    if (!journal || !journal->failed() || journalFailureReported.exchange(true)) return;
    const std::string why = journal->failure();
    metrics->journalWriteFailed(why);
    log->log(LogLevel::kError, "journal_write_failed",
             {{"run_id", runId}, {"error", why},
              {"detail", "nothing more is journalled: after a crash or kill the next start is a new run; /healthz "
                         "reports unhealthy"}});
  }

  // Restart: the journal's packets, in order, with the recorded hold-timeout and idle flushes, into
  // the raw queue ahead of any live packet (the live sources start afterwards; ZeroMQ holds their
  // input).
  void rerunJournal() {
    const JournalRecovery& rec = journal->recovery();
    std::size_t nextFlush = 0;
    std::uint64_t packets = 0;
    for (const auto& path : rec.segments) {
      std::ifstream in(path, std::ios::binary);
      telemetry::RawFileReader reader(in);
      std::span<const std::uint8_t> p;
      std::uint64_t offset = 0;
      while (!stopping.load() && reader.next(p, offset)) {
        raw.push(RawPacket{std::vector<std::uint8_t>(p.begin(), p.end()), SteadyClock::now(),
                           Origin::kJournal},
                 rawPacketBytes(p.size()));
        ++packets;
        for (; nextFlush < rec.flushAfter.size() && rec.flushAfter[nextFlush] <= packets;
             ++nextFlush) {
          RawPacket mark{{}, SteadyClock::now(), Origin::kFlushMarker};
          mark.idleSpacecraft = rec.flushSpacecraft.at(nextFlush);
          raw.push(std::move(mark), rawPacketBytes(0));
        }
      }
    }
    raw.push(RawPacket{{}, SteadyClock::now(), Origin::kJournalEnd});
    log->log(LogLevel::kInfo, "journal_rerun",
             {{"run_id", runId}, {"packets", packets}, {"segments", rec.segments.size()}});
  }

  // The spacecraft a packet's APID maps to, 0 when it is not mapped (for a drop's sc label).
  int spacecraftOf(std::uint16_t apid) const {
    const auto e = opt.config.apidMap.find(apid);
    return e ? e->spacecraft : 0;
  }

  void countIngestDrop(std::span<const std::uint8_t> packet) {
    const auto n = rawDropped.fetch_add(1) + 1;
    metrics->packetDropped(DropReason::kIngestQueueFull, spacecraftOf(apidOf(packet)));
    std::uint64_t suppressed = 0;
    if (log->rateLimit("ingest_queue_full", kWarnEvery, suppressed))
      log->log(LogLevel::kWarning, "ingest_queue_full",
               {{"dropped_total", n},
                {"suppressed", suppressed},
                {"detail",
                 "decode thread behind: packet dropped (staff_packets_dropped_total, status "
                 "rejected_by_reason)"}});
  }

  // One thread per source. The packet is looked at where the source received it (no copy): a
  // message whose framing is wrong (checkFraming: length, header, length field, CRC) is not copied
  // at all, only its verdict is queued for the decode thread to count; a packet that would not fit
  // into the ingest queue's octet bound is dropped, counted, before it is copied. So a flood of
  // malformed or excess input costs the CRC of each message and no memory (issue 19).
  void inputLoop(PacketSource* src) {
    std::span<const std::uint8_t> packet;
    std::uint64_t seeks = 0;  // replay control: the seeks already marked in the raw queue
    while (!stopping.load()) {
      if (!src->nextView(packet, 200)) {
        if (src->done()) break;
        continue;
      }
      const auto arrival = SteadyClock::now();
      if (src == replaySource && replaySource->seekEpoch() != seeks) {
        // The packet is the first after a seek: the marker goes ahead of it (replay waits).
        seeks = replaySource->seekEpoch();
        if (!raw.push(RawPacket{{}, arrival, Origin::kSeek}, rawPacketBytes(0))) break;
      }
      const auto framing = telemetry::checkFraming(packet);
      const std::size_t cost = rawPacketBytes(framing ? 0 : packet.size());
      if (replay) {
        if (!raw.waitForRoom(cost)) break;
      } else if (!raw.hasRoomFor(cost)) {
        countIngestDrop(packet);
        continue;
      }
      RawPacket p;
      p.arrival = arrival;
      if (framing) {
        p.origin = Origin::kRejected;
        p.reason = *framing;
        p.apid = apidOf(packet);
      } else {
        p.bytes.assign(packet.begin(), packet.end());
      }
      if (replay) {
        if (!raw.push(std::move(p), cost)) break;
      } else if (!raw.tryPush(std::move(p),
                              cost)) {  // another input thread took the room meanwhile
        countIngestDrop(packet);
      }
    }
  }

  // Live, a packet's room in its spacecraft's queue is decided before it is decoded (admit()), so
  // that a packet dropped for lack of room never reaches the tracker: the tracker sees the gap and
  // reports it with its missing samples, and every sample index stays accounted for. What the
  // front end releases is then queued whatever the bound (forcePush): at most the packets the
  // re-ordering window held beyond it. Replay and the journal re-run wait for room instead.
  void route(int sc, WorkItem item) {
    auto it = work.find(sc);
    if (it == work.end()) {
      const auto n = unconfigured.fetch_add(1) + 1;
      metrics->packetDropped(DropReason::kUnconfiguredSpacecraft, sc);
      std::uint64_t suppressed = 0;
      if (log->rateLimit("unconfigured." + std::to_string(sc), kWarnEvery, suppressed))
        log->log(LogLevel::kWarning, "unconfigured_spacecraft",
                 {{"sc", sc},
                  {"items_total", n},
                  {"suppressed", suppressed},
                  {"detail",
                   "a valid packet of a spacecraft not in the configuration: ignored "
                   "(staff_packets_dropped_total)"}});
      return;
    }
    const std::size_t cost = workItemBytes(item);
    if (replay || item.fromJournal || !pipelinesReady.load())
      it->second->push(std::move(item), cost);
    else
      it->second->forcePush(std::move(item), cost);
    metrics->queueDepth(sc, static_cast<double>(it->second->size()));
  }

  // Writes the FFTW wisdom file when something new was planned (calibration::exportWisdomFile).
  void saveWisdom() {
    const auto r = calibration::exportWisdomFile(opt.config.fftWisdomFile);
    if (r.written || r.failed)
      log->log(r.failed ? LogLevel::kWarning : LogLevel::kInfo, "fftw_wisdom",
               {{"detail", r.message}});
  }

  // Live: whether a packet of a configured spacecraft fits into that spacecraft's queue; if not it
  // is dropped here, before decoding, and counted (pipeline_queue_full).
  bool admit(const RawPacket& p, const telemetry::ApidMap& map) {
    if (replay || p.origin != Origin::kLive) return true;
    const auto entry = map.find(apidOf(p.bytes));
    if (!entry) return true;  // the decoder rejects it (apid)
    auto it = work.find(entry->spacecraft);
    if (it == work.end()) return true;  // valid or not, it goes no further than the front end
    const std::size_t cost = decodedBytesEstimate(p.bytes, entry->kind);
    if (it->second->hasRoomFor(cost)) return true;
    if (!pipelinesReady.load()) {  // still preparing: wait for it rather than drop (see run())
      it->second->waitForRoom(cost);
      return true;
    }
    const int sc = entry->spacecraft;
    const auto n = counters[sc]->queueDropped.fetch_add(1) + 1;
    metrics->packetDropped(DropReason::kPipelineQueueFull, sc);
    std::uint64_t suppressed = 0;
    if (log->rateLimit("pipeline_queue_full." + std::to_string(sc), kWarnEvery, suppressed))
      log->log(LogLevel::kWarning, "pipeline_queue_full",
               {{"sc", sc},
                {"dropped_total", n},
                {"suppressed", suppressed},
                {"detail",
                 "calibration behind: packet dropped before decoding (a gap follows; "
                 "staff_packets_dropped_total)"}});
    return false;
  }

  void decodeLoop() {
    telemetry::TelemetryFrontEnd fe(opt.config.apidMap, opt.config.tracker);
    std::vector<telemetry::FrontEndItem> items;
    std::map<std::pair<int, int>, SteadyClock::time_point> lastNotice;  // (sc, reason) -> last event
    auto lastPacket = SteadyClock::now();
    const auto reorderTimeout = std::chrono::duration<double>(opt.config.reorderTimeoutS);
    std::uint64_t journaled = 0;  // accepted packets of this run (journal re-run and live)
    bool fromJournal = false;     // the packet being delivered came from the journal
    auto deliver = [&](SteadyClock::time_point arrival) {
      for (auto& item : items) {
        const int sc = itemSpacecraft(item);
        if (const auto* t = std::get_if<telemetry::TrackedScience>(&item)) {
          metrics->samplesDecoded(sc, t->packet.n);
          if (auto c = counters.find(sc); c != counters.end()) {
            c->second->decoded.fetch_add(t->packet.n);
            c->second->lastPacketTt2000.store(t->packet.t0);
          }
          if (t->start) {
            metrics->segmentStarted(sc);
            if (t->start->missingSamples && *t->start->missingSamples > 0)
              metrics->missingSamples(sc, static_cast<std::uint64_t>(*t->start->missingSamples));
          }
        }
        route(sc, WorkItem{std::move(item), arrival, fromJournal});
      }
      items.clear();
    };
    // The verdicts of a front-end call: the offered packet's (when `o` is set: accepted, rejected,
    // or held and decided later) and those on packets it held before (fe.resolved()), and the
    // time steps it confirmed (ICD 8 v1.2).
    auto settle = [&](const telemetry::PacketOutcome* o) {
      if (o && o->accepted)
        packetAccepted(*o);
      else if (o && !o->held)
        packetRejected(fe, *o, fromJournal, lastNotice);
      for (const auto& r : fe.resolved()) {
        if (r.accepted)
          packetAccepted(r);
        else
          packetRejected(fe, r, fromJournal, lastNotice);
      }
      for (const auto& step : fe.timeSteps()) timeStep(step);
    };
    // End of a pass (tracker.idle_flush_s, live only): a spacecraft whose science input has been
    // silent that long has its segment ended as at a gap. Silence is measured on the input's
    // clock: the arrival of the packet being decoded, or now when none waits, so a decode thread
    // that was held up (FFTW planning at the start) does not see silence where there was none.
    // While the journal re-runs, only its recorded idle flushes apply.
    const bool idleFlushOn = !replay && opt.config.idleFlushS > 0.0;
    const auto idleAfter = std::chrono::duration_cast<SteadyClock::duration>(
        std::chrono::duration<double>(opt.config.idleFlushS));
    bool rerunning = recovering;
    std::map<int, SteadyClock::time_point> lastScience;  // configured sc -> last science taken
    for (const auto& [sc, q] : work) lastScience[sc] = SteadyClock::now();
    auto endIdleSegment = [&](int sc, SteadyClock::time_point at) {
      if (fe.endSegments(sc, items) == 0) return;
      // Journalled before the items go on, so that a re-run ends the segment at the same point.
      if (!fromJournal && journal) journal->markFlush(journaled, sc);
      settle(nullptr);
      deliver(at);
      route(sc, WorkItem{IdleFlush{}, at, fromJournal});
      metrics->idleFlush(sc);
      metrics->spacecraftReceiving(sc, false);
      log->log(LogLevel::kInfo, "idle_flush",
               {{"sc", sc},
                {"journal", fromJournal ? "1" : "0"},
                {"detail",
                 "no science input for tracker.idle_flush_s: the segment is ended and published "
                 "(the next packet starts a new one)"}});
    };
    auto checkIdle = [&](SteadyClock::time_point inputClock) {
      if (!idleFlushOn || rerunning) return;
      for (auto& [sc, last] : lastScience) {
        if (inputClock - last < idleAfter || !fe.segmentOpen(sc)) continue;
        fromJournal = false;
        endIdleSegment(sc, inputClock);
      }
    };
    for (;;) {
      auto p = raw.pop(std::chrono::milliseconds(100));
      if (!p) {
        if (raw.closedAndEmpty()) break;
        if (fe.held() > 0 && SteadyClock::now() - lastPacket > reorderTimeout) {
          fe.flush(items);
          // Journalled, so that a re-run releases the same items at the same point.
          if (journal) journal->markFlush(journaled);
          fromJournal = false;
          settle(nullptr);
          deliver(SteadyClock::now());
        }
        checkIdle(SteadyClock::now());
        continue;
      }
      lastPacket = p->arrival;
      fromJournal = p->origin == Origin::kJournal || p->origin == Origin::kFlushMarker;
      if (p->origin == Origin::kFlushMarker) {
        if (p->idleSpacecraft > 0) {
          endIdleSegment(p->idleSpacecraft, p->arrival);
          continue;
        }
        fe.flush(items);
        settle(nullptr);
        deliver(p->arrival);
        continue;
      }
      if (p->origin == Origin::kSeek) {
        // Replay control: every stream starts afresh; each spacecraft's segment ends here.
        fromJournal = false;
        fe.seek(items);
        settle(nullptr);
        deliver(p->arrival);
        for (const auto& [sc, q] : work) route(sc, WorkItem{Seek{}, p->arrival, false});
        log->log(LogLevel::kInfo, "replay_seek",
                 {{"detail", "seek applied: each spacecraft starts a new segment (reason seek)"}});
        continue;
      }
      if (p->origin == Origin::kJournalEnd) {
        for (const auto& [sc, q] : work) route(sc, WorkItem{JournalEnd{}, p->arrival, true});
        rerunning = false;
        for (auto& [sc, last] : lastScience) last = SteadyClock::now();
        continue;
      }
      checkIdle(p->arrival);
      if (!admit(*p, fe.apidMap())) continue;
      telemetry::PacketOutcome o;
      if (p->origin == Origin::kRejected) {
        fe.countRejected(p->reason);
        o.reason = p->reason;
        o.apid = p->apid;
      } else {
        o = fe.push(p->bytes, items);
        if (o.taken && o.kind == telemetry::PacketKind::kScience)
          if (auto it = lastScience.find(o.spacecraft); it != lastScience.end()) {
            it->second = p->arrival;
            if (p->origin == Origin::kLive) metrics->spacecraftReceiving(o.spacecraft, true);
          }
      }
      if (o.taken) {
        // Only packets the front end takes (released, or held: a re-ordering wait or a time
        // candidate, ICD 8 v1.2) change its state or the pipelines', and only they re-read as the
        // same packets (a garbage message would not): the journal holds exactly those, before
        // their items go to the workers, so that anything published derives from journalled input
        // and a re-run decides every held packet as this run did.
        ++journaled;
        if (journal && p->origin == Origin::kLive && !journal->append(p->bytes)) {
          metrics->journalPacketsNotWritten(1);
          checkJournal();
        }
      }
      settle(&o);
      deliver(p->arrival);
      {
        std::lock_guard lock(frontEndMu);
        frontEndSnapshot = fe.counters();
      }
    }
    fe.flush(items);
    settle(nullptr);
    deliver(SteadyClock::now());
    {
      std::lock_guard lock(frontEndMu);
      frontEndSnapshot = fe.counters();
    }
    for (auto& [sc, q] : work) q->close();
  }

  void packetAccepted(const telemetry::PacketOutcome& o) {
    metrics->packetReceived(o.spacecraft, o.kind);
    metrics->lastPacketTimestamp(o.spacecraft, unixNowS());
  }

  void timeStep(const telemetry::TimeStepEvent& step) {
    metrics->timeStep(step.spacecraft, step.kind);
    if (auto c = counters.find(step.spacecraft); c != counters.end())
      c->second->timeSteps.fetch_add(1);
    const std::string kind(telemetry::packetKindName(step.kind));
    std::uint64_t suppressed = 0;
    if (log->rateLimit("time_step." + std::to_string(step.spacecraft) + "." + kind, kWarnEvery,
                       suppressed)) {
      char apid[8];
      std::snprintf(apid, sizeof apid, "0x%03X", static_cast<unsigned>(step.apid));
      log->log(LogLevel::kWarning, "time_step",
               {{"sc", step.spacecraft},
                {"kind", kind},
                {"apid", apid},
                {"suppressed", suppressed},
                {"detail",
                 "the stream's time base changed, confirmed by the packets that followed (ICD 8 "
                 "v1.2)"}});
    }
  }

  // A rejected packet: counted, logged (rate-limited) and reported on the spacecraft's event topic
  // (coalesced: at most one event a second per spacecraft and reason).
  void packetRejected(const telemetry::TelemetryFrontEnd& fe, const telemetry::PacketOutcome& o,
                      bool fromJournal,
                      std::map<std::pair<int, int>, SteadyClock::time_point>& lastNotice) {
    // Attribute the rejection to a spacecraft when its APID is known (metric, event topic).
    int sc = o.spacecraft;
    if (sc == 0) {
      if (auto e = fe.apidMap().find(o.apid)) sc = e->spacecraft;
    }
    metrics->packetRejected(o.reason, sc);
    const std::string reasonName(telemetry::rejectReasonName(o.reason));
    std::uint64_t suppressed = 0;
    if (log->rateLimit("rejected." + reasonName, kWarnEvery, suppressed)) {
      char apid[8];
      std::snprintf(apid, sizeof apid, "0x%03X", static_cast<unsigned>(o.apid));
      log->log(LogLevel::kWarning, "packet_rejected",
               {{"reason", reasonName},
                {"apid", apid},
                {"sc", sc},
                {"total", fe.counters().rejected[static_cast<std::size_t>(o.reason)]},
                {"suppressed", suppressed}});
    }
    const auto key = std::make_pair(sc, static_cast<int>(o.reason));
    const auto now = SteadyClock::now();
    if (sc != 0 && !fromJournal &&
        (lastNotice.count(key) == 0 || now - lastNotice[key] >= std::chrono::seconds(1))) {
      lastNotice[key] = now;
      const auto count = fe.counters().rejected[static_cast<std::size_t>(o.reason)];
      route(sc, WorkItem{RejectionNotice{std::string(telemetry::rejectReasonName(o.reason)), o.apid,
                                         count},
                         now});
    }
  }

  // `prepared`: set once this worker has counted down workersPrepared (its caller counts down
  // for it when it fails before).
  void workerLoop(int sc, const pipeline::PipelineConfig& pcIn, bool& prepared) {
    pipeline::PipelineConfig pc = pcIn;
    pc.deconvolver.latency = replay ? calibration::DeconvolverLatency::kThroughput : calibration::DeconvolverLatency::kLow;
    pipeline::SpacecraftPipeline pipe(pc, calibrations.at(sc));
    if (!replay) pipe.prepare();  // live: FFTW planning before the daemon is ready, not at the first packet
    workersPrepared->count_down();
    prepared = true;
    HeaderContext ctx{runId, replay ? v1::REPLAY : v1::LIVE, calibrationIds[sc].first, calibrationIds[sc].second};
    // Restart re-prime (docs/journal.md): the journal's output is regenerated with a scratch
    // numbering; the first `skipUntil` deterministic messages were published before the restart and
    // are suppressed, later ones get the run's own sequence numbers; then the real sequencer.
    TopicSequencer scratch;
    std::uint64_t position = 0;  // deterministic messages of this spacecraft produced in this run
    std::uint64_t skipUntil = reprimeUntil.count(sc) ? reprimeUntil.at(sc) : 0;
    std::uint64_t suppressed = 0;
    bool priming = skipUntil > 0;
    bool abandoned = false;      // the re-run came up short: this worker publishes nothing more
    MessageBuilder builder(sc, opt.config.output, ctx, priming ? scratch : sequencer);
    ScCounters& cnt = *counters.at(sc);
    BoundedQueue<WorkItem>& q = *work.at(sc);
    pipeline::PipelineOutput po;
    std::vector<OutgoingMessage> msgs;
    auto publishAll = [&](SteadyClock::time_point arrival) {
      if (abandoned) {
        msgs.clear();
        po.clear();
        return;
      }
      for (const auto& e : po.events) logEvent(sc, e);
      for (const auto& e : po.events) {
        if (e.kind == pipeline::EventKind::kSegmentStart) {
          cnt.segments.fetch_add(1);
          if (e.start && e.start->missingSamples) cnt.missing.fetch_add(static_cast<std::uint64_t>(std::max<std::int64_t>(0, *e.start->missingSamples)));
        }
      }
      for (auto& m : msgs) {
        if (m.deterministic) ++position;
        if (priming) {
          if (m.deterministic && position <= skipUntil) {
            ++suppressed;
            continue;
          }
          restamp(m, sequencer.next(m.topic));
        }
        const PublishTag tag{true, m.deterministic ? sc : 0, position, m.sequence};
        const std::uint64_t n = m.samples;
        const std::string frame = m.frame;
        if (publishMessage(std::move(m), tag) && n > 0) {
          metrics->samplesPublished(sc, frame, n);
          if (frame == "sr2") {
            cnt.published.fetch_add(n);
            metrics->processingLatency(std::chrono::duration<double>(SteadyClock::now() - arrival).count());
          }
        }
      }
      msgs.clear();
      po.clear();
      if (priming && position >= skipUntil) {
        priming = false;
        builder.setSequencer(sequencer);
        log->log(
            LogLevel::kInfo, "journal_reprimed",
            {{"sc", sc},
             {"suppressed", suppressed},
             {"detail", "re-primed from the journal; messages already published were suppressed"}});
      }
      if (std::isfinite(builder.lastSpinPeriodS())) {
        cnt.spinPeriod.store(builder.lastSpinPeriodS());
        metrics->spinPeriod(sc, builder.lastSpinPeriodS());
      }
      if (std::isfinite(builder.lastBPerpNt())) {
        cnt.bPerp.store(builder.lastBPerpNt());
        metrics->dcBPerp(sc, builder.lastBPerpNt());
      }
      if (pipe.currentRate()) cnt.rate.store(static_cast<int>(*pipe.currentRate()));
    };
    // A full FFT block is mapped and published in pieces of kOutputChunkSamples (blocks of the
    // waveform topics stay open across pieces, so the messages are the same).
    SteadyClock::time_point arrival = SteadyClock::now();  // of the item being processed
    pipe.setOutputChunk(kOutputChunkSamples, [&](pipeline::PipelineOutput& out) {
      builder.add(out, false, msgs);
      publishAll(arrival);
      out.clear();
    });
    // Live: once the queue has been empty for kIdlePrepareDelay (the other spacecraft's packets of
    // the same second are through), the part of the next packet's deconvolver block that the
    // samples already received determine is computed (SpacecraftPipeline::prepareNextBlock), which
    // leaves about half the work for the packet's arrival (docs/performance.md, "Latency").
    bool idlePrepare = false;
    std::uint64_t preparedCounted = 0;
    // A new run with a journal: RUN_START says why it is new, ahead of the run's first data (a
    // subscriber connected by then receives it).
    bool runStartPending = journal && !recovering;
    for (;;) {
      auto item = q.pop(idlePrepare ? kIdlePrepareDelay : std::chrono::milliseconds(200));
      metrics->queueDepth(sc, static_cast<double>(q.size()));
      if (!item) {
        if (q.closedAndEmpty()) break;
        if (idlePrepare) {
          pipe.prepareNextBlock();
          idlePrepare = false;
        }
        continue;
      }
      idlePrepare = !replay;
      // Replay control: a pause holds the item here, before anything of it is calibrated.
      struct OutputHold {
        ReplayController* c;
        explicit OutputHold(ReplayController* ctl) : c(ctl) {
          if (c) c->enterOutput();
        }
        ~OutputHold() {
          if (c) c->leaveOutput();
        }
        OutputHold(const OutputHold&) = delete;
        OutputHold& operator=(const OutputHold&) = delete;
      } hold(replayControl.get());
      if (opt.beforeWorkItem) opt.beforeWorkItem(sc);
      if (std::holds_alternative<JournalEnd>(item->what)) {
        if (priming && position < skipUntil) {
          // The verified journal re-ran to fewer messages than were published: a setting that
          // shapes messages changed undetected. Continuing would publish indices twice under this
          // run id, so this spacecraft publishes nothing more, the checkpoint is marked, and the
          // daemon stops (exit 1); the next start is a new run.
          abandoned = true;
          const std::string why = "sc" + std::to_string(sc) + ": the journal re-run produced " + std::to_string(position) +
                                  " of the " + std::to_string(skipUntil) + " messages already published";
          log->log(
              LogLevel::kError, "journal_reprime_short",
              {{"sc", sc},
               {"reached", position},
               {"published", skipUntil},
               {"detail",
                "the run cannot be continued exactly: stopping; the next start is a new run"}});
          if (journal) journal->abandon(why);
          setFailure(why + " (docs/journal.md): restart to begin a new run");
          stopping.store(true);
          for (auto& src : sources) src->stop();
          statusCv.notify_all();
        }
        continue;
      }
      // Live: while packets wait behind this one (a burst, a catch-up after a stall), windows are
      // deferred to full FFT blocks, about 30 times cheaper per sample at CAA HBR than the
      // few-window blocks of kLow; with the queue empty every complete window is output at once.
      // Outputs do not depend on it (up to the direct/FFT rounding the equivalence tests allow), but
      // the waveform block boundaries do: with a journal, whose restart re-prime counts the messages
      // already published (docs/journal.md), the pipeline stays in kLow so that they are repeatable.
      arrival = item->arrival;
      if (runStartPending) {
        builder.runStart(newRunReason, msgs);
        runStartPending = false;
      }
      if (!replay && !journal) {
        pipe.setLatency(q.size() > 0 ? calibration::DeconvolverLatency::kThroughput
                                     : calibration::DeconvolverLatency::kLow,
                        po);
      }
      if (const auto* fe = std::get_if<telemetry::FrontEndItem>(&item->what)) {
        pipe.push(*fe, po);
        builder.add(po, !replay, msgs);
      } else if (std::holds_alternative<IdleFlush>(item->what)) {
        pipe.closeSegment(po);  // the last samples with EDGE, SEGMENT_END: as at a gap
        builder.add(po, true, msgs);
      } else if (std::holds_alternative<Seek>(item->what)) {
        pipe.seek(po);  // replay control: as at a gap, and the spin model and attitude afresh
        builder.add(po, true, msgs);
      } else if (std::holds_alternative<RejectionNotice>(item->what)) {
        builder.add(po, !replay, msgs);
        const auto& r = std::get<RejectionNotice>(item->what);
        builder.rejection(r.reason, r.apid, r.count, msgs);
      }
      publishAll(item->arrival);
      if (const std::uint64_t p = pipe.preparedBlocks(); p > preparedCounted) {
        metrics->preparedBlocks(sc, p - preparedCounted);
        preparedCounted = p;
      }
    }
    arrival = SteadyClock::now();
    pipe.flush(po);
    builder.add(po, true, msgs);
    builder.finish(msgs);
    publishAll(SteadyClock::now());
  }

  // Segment starts with a cause other than the first packet, mode changes, attitude updates and
  // sun-pulse verdicts: what an operator wants in the journal (the event topic has them all).
  void logEvent(int sc, const pipeline::PipelineEvent& e) {
    switch (e.kind) {
      case pipeline::EventKind::kSegmentStart: {
        Logger::Fields f{{"sc", sc},
                         {"segment", e.segment},
                         {"reason", e.reason},
                         {"rate", std::string(core::bitRateName(e.rate))},
                         {"first_sample_index", e.firstSampleIndex}};
        if (e.start && e.start->missingSamples)
          f.emplace_back("missing_samples", *e.start->missingSamples);
        // Expected starts are info: the first, one after an idle flush (a new pass or a resumed
        // feed), a rate change that continues the timeline (a planned NBR/HBR switch). A gap, a
        // jump or a rate change with samples missing is a warning.
        const bool planned =
            e.reason == "first" || e.reason == "after_idle_flush" || e.reason == "seek" ||
            (e.reason == "rate_change" && e.start && e.start->missingSamples.value_or(1) == 0);
        log->log(planned ? LogLevel::kInfo : LogLevel::kWarning, "segment_start", f);
        break;
      }
      case pipeline::EventKind::kModeChange:
        log->log(LogLevel::kInfo, "mode_change",
                 {{"sc", sc},
                  {"from", std::string(core::bitRateName(e.previousRate))},
                  {"to", std::string(core::bitRateName(e.rate))}});
        break;
      case pipeline::EventKind::kSegmentEnd:
        log->log(LogLevel::kDebug, "segment_end",
                 {{"sc", sc}, {"segment", e.segment}, {"samples", e.samples}});
        break;
      default:
        log->log(LogLevel::kDebug, "pipeline_event",
                 {{"sc", sc}, {"kind", static_cast<int>(e.kind)}, {"reason", e.reason}});
        break;
    }
  }

  v1::Status status() {
    v1::Status s;
    auto* h = s.mutable_header();
    h->set_schema_version(1);
    h->set_mode(replay ? v1::REPLAY : v1::LIVE);
    h->set_run_id(runId);
    h->set_sequence(sequencer.next(kStatusTopic));
    h->set_calibration_id(calibrationId);
    h->set_published_unix_ns(static_cast<std::int64_t>(unixNowS() * 1e9));
    s.set_uptime_s(std::chrono::duration<double>(SteadyClock::now() - started).count());
    telemetry::FrontEndCounters fc;
    {
      std::lock_guard lock(frontEndMu);
      fc = frontEndSnapshot;
    }
    std::uint64_t pipelineDropped = 0;  // dropped before decoding, so not among fc.packets
    for (const auto& [sc, c] : counters) pipelineDropped += c->queueDropped.load();
    s.set_messages_offered(fc.packets + rawDropped.load() + pipelineDropped);
    s.set_packets_rejected(fc.rejectedTotal());
    for (std::size_t r = 0; r < telemetry::kRejectReasonCount; ++r)
      (*s.mutable_rejected_by_reason())[std::string(telemetry::rejectReasonName(static_cast<telemetry::RejectReason>(r)))] = fc.rejected[r];
    if (rawDropped.load() > 0) (*s.mutable_rejected_by_reason())["ingest_queue_full"] = rawDropped.load();
    std::uint64_t queueDropped = 0;
    for (const auto& [sc, c] : counters) queueDropped += c->queueDropped.load();
    if (queueDropped > 0) (*s.mutable_rejected_by_reason())["pipeline_queue_full"] = queueDropped;
    if (unconfigured.load() > 0) (*s.mutable_rejected_by_reason())["unconfigured_spacecraft"] = unconfigured.load();
    for (const auto& [sc, c] : counters) {
      auto* x = s.add_spacecraft();
      x->set_spacecraft(static_cast<std::uint32_t>(sc));
      const int rate = c->rate.load();
      x->set_rate(rate < 0 ? v1::RATE_UNSPECIFIED : toProto(static_cast<core::BitRate>(rate)));
      x->set_samples_decoded(c->decoded.load());
      x->set_samples_published(c->published.load());
      x->set_segments(c->segments.load());
      x->set_missing_samples(c->missing.load());
      x->set_spin_period_s(c->spinPeriod.load());
      x->set_b_perp_nt(c->bPerp.load());
      x->set_last_packet_tt2000_ns(c->lastPacketTt2000.load());
      x->set_queue_depth(work.at(sc)->size());
      x->set_time_steps(c->timeSteps.load());
    }
    for (const auto& [topic, n] : publisher->droppedByTopic()) (*s.mutable_publish_dropped_by_topic())[topic] = n;
    s.set_input_done(inputDone.load());
    s.set_version(opt.version);
    return s;
  }

  void statusLoop() {
    const auto interval = std::chrono::duration_cast<SteadyClock::duration>(
        std::chrono::duration<double>(opt.config.output.statusIntervalS));
    // systemd's watchdog (WatchdogSec=): WATCHDOG=1 every half period from this loop, between the
    // status messages when the period is shorter than output.status_interval_s.
    const auto ping =
        std::chrono::duration_cast<SteadyClock::duration>(notifier.watchdogInterval());
    auto nextStatus = SteadyClock::now() + interval;
    auto nextPing = ping.count() > 0 ? SteadyClock::now() : SteadyClock::time_point::max();
    std::unique_lock lock(statusMu);
    while (!stopping.load() && !inputDone.load()) {
      statusCv.wait_until(lock, std::min(nextStatus, nextPing));
      if (stopping.load() || inputDone.load()) break;
      const auto now = SteadyClock::now();
      if (now >= nextPing) {
        notifier.watchdog();
        nextPing = now + ping;
      }
      if (now < nextStatus) continue;
      nextStatus = now + interval;
      checkJournal();
      checkPublisher();
      std::string payload;
      const v1::Status s = status();
      s.SerializeToString(&payload);
      publishAs(std::string(kStatusTopic), std::move(payload), PublishTag{true, 0, 0, s.header().sequence()});
      notifier.status(statusLine());
      watchMemory();
      for (const auto& [topic, n] : publisher->droppedByTopic()) {
        auto& seen = dropsLogged[topic];
        if (n > seen) {
          log->log(LogLevel::kWarning, "publish_dropped",
                   {{"topic", topic},
                    {"new", n - seen},
                    {"total", n},
                    {"detail", "a subscriber's queue was full (a lower bound, docs/topics.md)"}});
          seen = n;
        }
      }
    }
  }
  std::map<std::string, std::uint64_t> dropsLogged;  // status thread only
  std::atomic<bool> publisherFailureReported{false};  // checkPublisher() logged it

  // Status thread, every status interval: the queues' octets and the resident set to the metrics;
  // after a burst (the queues held kTrimAfterQueueBytes or more and hold a quarter of that or less
  // now) the freed memory goes back to the system. glibc keeps what a thread freed in that
  // thread's arena and returns only the top of a heap by itself: after a 6 s flood of valid HBR
  // packets RSS was 72 MiB without this, 49 MiB with it (peak 102-115 MiB, baseline 29 MiB; one
  // run each, docs/reliability.md "Adversarial test").
  void watchMemory() {
    std::size_t now = raw.bytes(), peak = raw.takePeakBytes();
    metrics->queueBytes("ingest", 0, static_cast<double>(raw.bytes()));
    for (auto& [sc, q] : work) {
      const std::size_t b = q->bytes();
      now += b;
      peak += q->takePeakBytes();
      metrics->queueBytes("pipeline", sc, static_cast<double>(b));
    }
    const std::size_t pub = publisher->queueBytes();
    now += pub;
    peak += pub;
    metrics->queueBytes("publish", 0, static_cast<double>(pub));
    trimPeakBytes = std::max(trimPeakBytes, peak);
    if (trimPeakBytes >= kTrimAfterQueueBytes && now <= trimPeakBytes / 4) {
#ifdef __GLIBC__
      ::malloc_trim(0);
#endif
      trimPeakBytes = 0;
    }
    metrics->residentMemory(residentBytes());
  }
};

Daemon::Daemon(DaemonOptions options) : impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.opt = std::move(options);
  d.replay = d.opt.replayFile.has_value();
  // Replay applies back-pressure (blocking pushes), so deep queues only hold packets read ahead of
  // the workers: with the live bounds a sustained 4-spacecraft HBR replay kept tens of MiB of
  // decoded packets queued (docs/performance.md, "Memory"). A few FFT blocks of read-ahead suffice.
  if (d.replay) d.raw.setCapacity(kReplayRawQueuePackets);
  const DaemonConfig& cfg = d.opt.config;
  d.raw.setByteCapacity(static_cast<std::size_t>(cfg.ingestQueueBytes));
  // The same loading and checks as staffd --check-config (DaemonCalibrations.hpp).
  DaemonCalibrations cals = loadDaemonCalibrations(cfg);
  d.calibrations = std::move(cals.bySpacecraft);
  d.calibrationIds = std::move(cals.ids);
  for (const auto& pc : cfg.spacecraft) {
    const int sc = pc.spacecraft;
    const auto liveBound = static_cast<std::size_t>(cfg.queuePacketsPerSpacecraft);
    d.work[sc] = std::make_unique<BoundedQueue<WorkItem>>(
        d.replay ? std::min(kReplayWorkQueueItems, liveBound) : liveBound,
        static_cast<std::size_t>(cfg.queueBytesPerSpacecraft));
    d.counters[sc] = std::make_unique<ScCounters>();
  }
  d.calibrationId = cals.combinedId;
  MetricsConfig mc = cfg.metrics;
  mc.version = d.opt.version;
  mc.calibrationId = d.calibrationId;
  for (const auto& pc : cfg.spacecraft) mc.spacecraft.push_back(pc.spacecraft);
  d.log = std::make_unique<Logger>(cfg.logLevel, cfg.logJson);
  // FFTW wisdom before any deconvolver is planned (the workers plan; docs/performance.md).
  const auto wisdom = calibration::importWisdomFile(cfg.fftWisdomFile);
  d.log->log(wisdom.warning() ? LogLevel::kWarning : LogLevel::kInfo, "fftw_wisdom",
             {{"detail", wisdom.message}});
  d.metrics = std::make_unique<Metrics>(mc);
  for (const auto& [sc, ids] : d.calibrationIds) {
    d.metrics->calibrationInfo(sc, "nbr", ids.first);
    d.metrics->calibrationInfo(sc, "hbr", ids.second);
  }
  PublisherConfig pubConfig = cfg.publisher;
  // Replay is lossless for its subscribers too: a full subscriber slows the replay down (up to
  // output.replay_subscriber_wait_s per message) instead of missing data. Live never waits.
  // Since a full subscriber is waited for, a deep per-subscriber queue only holds memory (HBR
  // waveform blocks are ~8 KiB: 10000 of them ~80 MiB): replay caps it at kReplayQueueMessages. So
  // is the publisher's own queue: the workers wait for room in it (replay publishes waiting), so a
  // deeper one is only read-ahead held in memory (a 70 MiB peak RSS in one of three 4-spacecraft
  // HBR replays with output.queue_messages 100000, docs/performance.md "Memory").
  if (d.replay) {
    pubConfig.subscriberWait = pubConfig.replaySubscriberWait;
    pubConfig.sendHighWaterMark = std::min(pubConfig.sendHighWaterMark, kReplayQueueMessages);
    pubConfig.queueCapacity = std::min<std::size_t>(pubConfig.queueCapacity, kReplayQueueMessages);
  }
  d.publisher = std::make_unique<Publisher>(pubConfig, d.metrics.get());
  if (!d.replay && cfg.journal.enabled()) {
    d.journal = std::make_unique<InputJournal>(cfg.journal);
    const JournalRecovery& rec = d.journal->recovery();
    const std::string shaping = pipelineId(cfg);
    if (rec.recover && rec.calibrationId != d.calibrationId) {
      d.newRunReason = "run " + rec.runId + " used calibration " + rec.calibrationId + ", this configuration " +
                       d.calibrationId + ": a re-run would not reproduce what was published";
      d.log->log(LogLevel::kWarning, "journal_new_run",
                 {{"run_id", d.runId}, {"previous_run", rec.runId}, {"reason", d.newRunReason}});
    } else if (rec.recover && rec.pipelineId != shaping) {
      d.newRunReason = "run " + rec.runId + " used other message settings (apid_map, tracker, spacecraft, " +
                       "output cadences: " + rec.pipelineId + ", now " + shaping + "): a re-run would not " +
                       "reproduce the messages published";
      d.log->log(LogLevel::kWarning, "journal_new_run",
                 {{"run_id", d.runId}, {"previous_run", rec.runId}, {"reason", d.newRunReason}});
    } else if (rec.recover) {
      // The same run continues: same run_id, sequences and sample indices go on (docs/journal.md).
      d.runId = rec.runId;
      d.recovering = true;
      for (const auto& [topic, next] : rec.sequences) d.sequencer.restore(topic, next);
      d.reprimeUntil = rec.positions;
      Logger::Fields f{
          {"run_id", d.runId},
          {"segments", rec.segments.size()},
          {"packets", rec.end.packets},
          {"checkpointed_packets", rec.checkpointed.packets},
          {"detail",
           "continuing run after an unclean stop: the journal holds what the checkpoint needs; "
           "re-priming from it"}};
      if (rec.truncatedTailBytes > 0)
        f.emplace_back("torn_tail_octets_cut", rec.truncatedTailBytes);
      d.log->log(LogLevel::kWarning, "journal_continue", f);
    } else {
      // A damaged or missing journal is a warning (what was published may now be published again,
      // under the new run id); a clean stop or a first start is not.
      d.newRunReason = rec.reason.empty() ? "no journal yet in " + cfg.journal.directory : rec.reason;
      const bool benign = rec.reason.empty() || rec.reason.ends_with("ended cleanly");
      d.log->log(benign ? LogLevel::kInfo : LogLevel::kWarning, "journal_new_run",
                 {{"run_id", d.runId}, {"previous_run", rec.runId}, {"reason", d.newRunReason}});
    }
    d.journal->start(d.runId, d.calibrationId, shaping);
    d.publisher->setSentObserver(d.journal.get());
  }
  if (d.replay) {
    // Progress goes to the log as the file is read, skipped octets included (an endless input that
    // holds no packet shows as skipped_bytes growing; docs/operations.md).
    ReplayOptions ro = d.opt.replay;
    ro.progressInterval = kReplayProgressEvery;
    Logger* log = d.log.get();
    auto src =
        std::make_unique<FileReplaySource>(*d.opt.replayFile, ro, [log](const ReplayProgress& p) {
          Logger::Fields f{{"packets", p.packets}, {"skipped_bytes", p.skippedBytes}};
          if (p.fileSize > 0) {
            char pct[16];
            std::snprintf(pct, sizeof pct, "%.1f", 100.0 * p.fraction());
            f.emplace_back("percent", pct);
          }
          f.emplace_back("finished", p.finished ? "1" : "0");
          log->log(p.skippedBytes > 0 ? LogLevel::kWarning : LogLevel::kInfo, "replay_progress", f);
        });
    d.replaySource = src.get();
    // Replay control (issue 16 item 4): pause, resume, seek and speed act on this source.
    d.replayControl = std::make_unique<ReplayController>(d.opt.replay.speed, d.opt.replay.start,
                                                         d.opt.replay.stop);
    src->setController(d.replayControl.get());
    d.sources.push_back(std::move(src));
    d.inputEndpoints.push_back("file:" + *d.opt.replayFile);
  } else {
    for (const auto& in : cfg.inputs) {
      auto src = std::make_unique<ZmqPacketSource>(in, d.metrics.get());
      d.inputEndpoints.push_back(src->endpoint());
      d.sources.push_back(std::move(src));
    }
  }
  // Replay control (issue 16 item 4): the control socket, bound now (a port in use fails the
  // start); a live daemon answers status only.
  if (cfg.control.enabled()) {
    Metrics* metrics = d.metrics.get();
    d.controlServer = std::make_unique<ControlServer>(
        cfg.control,
        [&d](const v1::ControlRequest& req) {
          return answerControl(req, d.replayControl.get(), d.runId);
        },
        [metrics] { metrics->connectionRefused("control"); });
  }
}

Daemon::~Daemon() {
  stop();
  Impl& d = *impl_;
  if (d.controlServer) d.controlServer->stop();
  for (auto& t : d.inputThreads)
    if (t.joinable()) t.join();
  if (d.decodeThread.joinable()) d.decodeThread.join();
  for (auto& t : d.workers)
    if (t.joinable()) t.join();
  if (d.statusThread.joinable()) d.statusThread.join();
}

int Daemon::run() {
  Impl& d = *impl_;
  if (d.controlServer) d.controlServer->start();  // replay control: answers from now on
  std::latch prepared(static_cast<std::ptrdiff_t>(d.opt.config.spacecraft.size()));
  d.workersPrepared = &prepared;
  d.decodeThread = std::thread([&d] {
    d.guarded("decode", 0, [&d] { d.decodeLoop(); });
    // After a failure: the workers end with what they hold; the raw queue is emptied so that no
    // input thread waits for room (replay) before it sees the stop.
    for (auto& [sc, q] : d.work) q->close();
    while (!d.raw.closedAndEmpty()) d.raw.pop(std::chrono::milliseconds(100));
  });
  for (const auto& pc : d.opt.config.spacecraft)
    d.workers.emplace_back([&d, pc] {
      bool countedDown = false;
      d.guarded("worker", pc.spacecraft, [&] { d.workerLoop(pc.spacecraft, pc, countedDown); });
      if (!countedDown) d.workersPrepared->count_down();
      // After a failure: the spacecraft's queue is emptied until the decode thread closes it, so
      // that the decode thread never waits for room in it (replay).
      BoundedQueue<WorkItem>& q = *d.work.at(pc.spacecraft);
      while (!q.closedAndEmpty()) q.pop(std::chrono::milliseconds(100));
    });
  d.statusThread = std::thread([&d] { d.guarded("status", 0, [&d] { d.statusLoop(); }); });
  auto startInputs = [&d] {
    for (auto& src : d.sources)
      d.inputThreads.emplace_back([&d, p = src.get()] { d.guarded("input", 0, [&d, p] { d.inputLoop(p); }); });
  };
  // Without a journal to re-run first, the inputs start at once: what arrives while the pipelines
  // are prepared (FFTW planning: seconds, more on a loaded machine) waits in the daemon's own
  // bounded queues (the decode thread waits for room until then) instead of in ZeroMQ's per-sender
  // pipes, which hold only receive_high_water_mark messages (issue 19).
  // With a journal (a deployment that restarts after a crash), nothing is published for
  // journal.resume_wait_s after the output is bound: the subscribers of the previous run reconnect
  // (ZeroMQ retries every 100 ms) before the re-run publishes what the crash withheld, or a
  // sender's backlog comes in.
  const bool resumeWait = d.journal && d.opt.config.journal.resumeWaitS > 0.0;
  if (!d.recovering && !resumeWait) startInputs();
  const auto bound = SteadyClock::now();
  prepared.wait();
  d.saveWisdom();  // live: every deconvolver is planned now
  d.pipelinesReady.store(true);
  if (resumeWait) {
    const auto until = bound + std::chrono::duration_cast<SteadyClock::duration>(
                                   std::chrono::duration<double>(d.opt.config.journal.resumeWaitS));
    while (!d.stopping.load() && SteadyClock::now() < until)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (d.recovering) d.rerunJournal();
  if (d.recovering || resumeWait) startInputs();
  d.metrics->setReady(true);
  if (!d.stoppingNotified.load() && !d.notifier.ready(d.statusLine()))  // not after a stop
    d.log->log(LogLevel::kWarning, "sd_notify",
               {{"detail", "READY=1 not delivered: " + d.notifier.error()}});
  {
    std::string inputs;
    for (const auto& e : d.inputEndpoints) inputs += (inputs.empty() ? "" : ",") + e;
    d.log->log(LogLevel::kInfo, "start",
               {{"run_id", d.runId},
                {"mode", d.replay ? "replay" : "live"},
                {"version", d.opt.version},
                {"calibration_id", d.calibrationId},
                {"inputs", inputs},
                {"output", d.publisher->endpoint()},
                {"metrics_port", d.metrics->boundPort()}});
  }
  for (auto& t : d.inputThreads) t.join();
  d.inputThreads.clear();
  d.notifyStopping();  // the end of a replay's input (a stop() has sent it already)
  d.raw.close();
  d.decodeThread.join();
  for (auto& t : d.workers) t.join();
  d.workers.clear();
  d.saveWisdom();  // replay plans at the first packet of each rate
  d.inputDone.store(true);
  d.statusCv.notify_all();
  d.statusThread.join();
  // A last status (input_done) then close: the publisher flushes its queue within its linger.
  std::string payload;
  const v1::Status last = d.status();
  last.SerializeToString(&payload);
  d.publishAs(std::string(kStatusTopic), std::move(payload), PublishTag{});
  d.metrics->setReady(false);
  d.publisher->close();
  d.checkPublisher();
  if (d.journal) {
    d.checkJournal();
    d.journal->closeClean();
  }
  if (d.replaySource) {
    // Wrong input is an error (issue 14 item 5): a file with no valid packet, cut mid-packet or
    // mostly garbage exits 1 saying what it looks like, after what it held was published.
    telemetry::RawInputReport r = d.replaySource->inputReport();
    r.validPackets = 0;
    for (const auto a : d.frontEndSnapshot.accepted) r.validPackets += a;
    if (d.replaySource->inputError()) r.end = telemetry::RawInputEnd::kInterrupted;
    if (auto problem = telemetry::rawInputProblem(r, d.opt.inputPolicy)) {
      d.setFailure(*d.opt.replayFile + ": " + *problem);
      d.log->log(LogLevel::kError, "replay_input_rejected",
                 {{"file", *d.opt.replayFile},
                  {"problem", *problem},
                  {"bytes_read", r.stats.bytesRead},
                  {"skipped_bytes", r.stats.skippedBytes}});
    } else if (d.replaySource->inputError()) {
      d.setFailure(*d.opt.replayFile + ": read error after " + std::to_string(r.stats.bytesRead) + " octets");
    }
  }
  {
    Logger::Fields f{{"run_id", d.runId},
                     {"uptime_s", last.uptime_s()},
                     {"messages_offered", last.messages_offered()},
                     {"packets_rejected", last.packets_rejected()}};
    if (d.replaySource) f.emplace_back("skipped_bytes", d.replaySource->readStats().skippedBytes);
    for (const auto& x : last.spacecraft()) {
      const std::string p = "sc" + std::to_string(x.spacecraft()) + "_";
      f.emplace_back(p + "samples_decoded", x.samples_decoded());
      f.emplace_back(p + "samples_published", x.samples_published());
      f.emplace_back(p + "missing_samples", x.missing_samples());
    }
    d.log->log(LogLevel::kInfo, "stop", f);
  }
  std::lock_guard lock(d.failureMu);
  return d.failureText.empty() ? 0 : 1;
}

const std::string& Daemon::failure() const { return impl_->failureText; }

void Daemon::stop() {
  Impl& d = *impl_;
  d.stopping.store(true);
  if (d.replayControl) d.replayControl->shutdown();  // a paused replay goes on, to its end
  d.notifyStopping();
  for (auto& s : d.sources) s->stop();
  d.statusCv.notify_all();
}

std::string Daemon::outputEndpoint() const { return impl_->publisher->endpoint(); }
std::string Daemon::controlEndpoint() const {
  return impl_->controlServer ? impl_->controlServer->endpoint() : std::string();
}
std::vector<std::string> Daemon::inputEndpoints() const { return impl_->inputEndpoints; }
std::uint16_t Daemon::metricsPort() const { return impl_->metrics->boundPort(); }
const std::string& Daemon::runId() const { return impl_->runId; }
std::string Daemon::calibrationId() const { return impl_->calibrationId; }

}  // namespace staff::transport
