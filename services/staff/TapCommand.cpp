// staff tap ENDPOINT: prints what a daemon publishes and reports sequence and sample-index gaps.
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <zmq.hpp>

#include "common/Args.hpp"
#include "common/CsvWriter.hpp"
#include "common/Json.hpp"
#include "common/SignalStop.hpp"
#include "config/Topics.hpp"
#include "core/Time.hpp"
#include "net/CurveKeys.hpp"
#include "staff/Commands.hpp"
#include "staff/v1/messages.pb.h"

namespace staff::cli {
namespace {

constexpr const char* kHelp =
    R"(usage: staff tap ENDPOINT [--topic PREFIX ...] [--csv] [--count N] [--seconds S]

Subscribes to a daemon's output (its XPUB endpoint, e.g. tcp://127.0.0.1:5556) and prints one line
per message on stdout: topic, header fields and size (docs/topics.md).

  --topic PREFIX  subscribe to topics starting with PREFIX (repeatable; default: everything),
                  e.g. staff.sc1. or staff.status
  --csv           print the waveform samples instead, one CSV row per sample:
                  topic,sc,sequence,sample_index,tt2000_ns,bx_nt,by_nt,bz_nt,quality
  --count N       stop after N messages
  --seconds S     stop after S seconds
  --curve-server-key FILE  the daemon's CURVE public key (its NAME.pub, docs/security.md)
  --curve-key NAME         this client's key pair NAME.secret / NAME.pub (staff keygen --out NAME),
                           NAME.pub being on the daemon's output.curve.allowed_clients

On stderr it reports, as they happen, header.sequence gaps per topic (a repeat of the last
sequence number is a late-joiner re-send, not a gap; a new run id starts afresh) and, on waveform
topics, first_sample_index discontinuities per (spacecraft, topic). At the end (count, time,
SIGINT or SIGTERM) a JSON summary goes to stderr: messages per topic, gaps, missing messages,
repeats, index discontinuities. Exit status 0.
)";

struct TopicTrack {
  std::string runId;
  std::uint64_t lastSequence = 0;
  bool seen = false;
  std::uint64_t messages = 0;
  std::uint64_t gaps = 0;                  // sequence jumps forward by more than one
  std::uint64_t missing = 0;               // messages those jumps skipped
  std::uint64_t repeats = 0;               // same sequence as the last one (late-joiner re-send)
  std::uint64_t backwards = 0;             // sequence lower than the last one in the same run
  std::uint64_t runChanges = 0;            // run id changed: the daemon restarted
  std::uint64_t indexDiscontinuities = 0;  // waveform: first_sample_index != previous + n
  std::optional<std::uint64_t> nextIndex;  // waveform: expected next first_sample_index
};

const char* rateName(v1::Rate r) {
  return r == v1::NBR ? "NBR" : r == v1::HBR ? "HBR" : "-";
}
const char* modeName(v1::Mode m) {
  return m == v1::LIVE ? "LIVE" : m == v1::REPLAY ? "REPLAY" : "-";
}

std::string headerText(const v1::Header& h) {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "seq=%" PRIu64 " sc=%u rate=%s mode=%s run=%s first_sample_index=%" PRIu64 " t0=%s",
                h.sequence(), h.spacecraft(), rateName(h.rate()), modeName(h.mode()),
                h.run_id().c_str(), h.first_sample_index(),
                core::formatUtcIso(h.first_sample_tt2000_ns(), 3).c_str());
  return buf;
}

JsonObject perTopic(const std::map<std::string, TopicTrack>& tracks,
                    std::uint64_t TopicTrack::*field) {
  JsonObject o;
  for (const auto& [topic, t] : tracks) o.add(topic, t.*field);
  return o;
}

// What the command line asks for (parseTapOptions).
struct TapOptions {
  std::string endpoint;
  std::uint64_t maxMessages = 0;  // 0: no limit
  double seconds = 0.0;           // 0: no limit
  bool csvMode = false;
  std::vector<std::string> prefixes;
  std::optional<std::string> serverKey, clientKey;
};

TapOptions parseTapOptions(const Args& args) {
  TapOptions o;
  if (args.positionals().size() != 1) throw UsageError("give exactly one ENDPOINT");
  o.endpoint = args.positionals()[0];
  const double countArg = args.number("count", 0.0);
  if (countArg < 0 || countArg != std::floor(countArg))
    throw UsageError("--count needs a whole number");
  o.maxMessages = static_cast<std::uint64_t>(countArg);
  o.seconds = args.number("seconds", 0.0);
  if (!(o.seconds >= 0.0)) throw UsageError("--seconds needs a positive number");
  o.csvMode = args.flag("csv");
  o.prefixes = args.all("topic");
  if (o.prefixes.empty()) o.prefixes.push_back("");
  o.serverKey = args.option("curve-server-key");
  o.clientKey = args.option("curve-key");
  if (o.serverKey.has_value() != o.clientKey.has_value())
    throw UsageError("--curve-server-key and --curve-key go together");
  return o;
}

// Subscribes `sub` to the prefixes (with CURVE when asked) and connects it. Returns 0, or the exit
// status after the message on stderr (2: a CURVE key problem, 1: cannot connect).
int connectSubscriber(zmq::socket_t& sub, const TapOptions& o) {
  sub.set(zmq::sockopt::linger, 0);
  for (const auto& p : o.prefixes) sub.set(zmq::sockopt::subscribe, p);
  if (o.serverKey) {
    try {
      transport::applyCurveClient(sub.handle(), *o.serverKey, *o.clientKey);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "staff tap: %s\n", e.what());
      return 2;
    }
  }
  try {
    sub.connect(o.endpoint);
  } catch (const zmq::error_t& e) {
    std::fprintf(stderr, "staff tap: cannot connect %s: %s\n", o.endpoint.c_str(), e.what());
    return 1;
  }
  return 0;
}

// One message's payload decoded by its topic kind: the header and the kind's line detail.
struct Decoded {
  const v1::Header* header = nullptr;  // null or !ok: undecodable
  bool ok = true;
  std::string detail;
  std::uint64_t samples = 0;  // waveform samples
};

// The message objects, reused from message to message; wf holds the last waveform decoded.
struct TapDecoder {
  v1::WaveformBlock wf;
  v1::DcField dc;
  v1::Spectrum spectrum;
  v1::Event event;
  v1::Status status;
  v1::CrossCalibration xcal;
  v1::WavePolarisation waves;
  v1::NoiseFloor noise;

  Decoded decode(transport::TopicKind kind, const std::string& payload);
  std::string dcDetail() const;
  std::string statusDetail() const;
  std::string xcalDetail() const;
};

std::string TapDecoder::dcDetail() const {
  char buf[160];
  std::snprintf(buf, sizeof buf, "b_perp_nt=%.3f phase_deg=%.2f spin_period_s=%.4f quality=%u",
                dc.b_perp_nt(), dc.phase_deg(), dc.spin_period_s(), dc.quality());
  return buf;
}

std::string TapDecoder::statusDetail() const {
  char buf[160];
  std::snprintf(buf, sizeof buf,
                "uptime_s=%.1f messages_offered=%" PRIu64 " packets_rejected=%" PRIu64,
                status.uptime_s(), status.messages_offered(), status.packets_rejected());
  return buf;
}

std::string TapDecoder::xcalDetail() const {
  std::string detail =
      "dc=" + std::to_string(xcal.dc_size()) + " bands=" + std::to_string(xcal.bands_size());
  if (xcal.dc_statistics_size() > 0) {
    char buf[120];
    std::snprintf(buf, sizeof buf, " ratio_mean=%.6f phase_mean_deg=%.3f count=%" PRIu64,
                  xcal.dc_statistics(0).ratio_mean(), xcal.dc_statistics(0).phase_mean_deg(),
                  xcal.dc_statistics(0).ratio_count());
    detail += buf;
  }
  return detail;
}

Decoded TapDecoder::decode(transport::TopicKind kind, const std::string& payload) {
  Decoded d;
  switch (kind) {
    case transport::TopicKind::kWaveformSr2:
    case transport::TopicKind::kWaveformGse:
      d.ok = wf.ParseFromString(payload);
      d.header = &wf.header();
      d.samples = static_cast<std::uint64_t>(wf.bx_nt_size());
      d.detail = "n=" + std::to_string(d.samples) + " frame=" + v1::Frame_Name(wf.frame()) +
                 " dc=" + (wf.dc_included() ? "1" : "0") +
                 " segment=" + std::to_string(wf.segment());
      break;
    case transport::TopicKind::kDcSr2:
      d.ok = dc.ParseFromString(payload);
      d.header = &dc.header();
      d.detail = dcDetail();
      break;
    case transport::TopicKind::kSpectraSr2:
      d.ok = spectrum.ParseFromString(payload);
      d.header = &spectrum.header();
      d.detail = "bins=" + std::to_string(spectrum.frequency_hz_size()) +
                 " nfft=" + std::to_string(spectrum.nfft());
      break;
    case transport::TopicKind::kEvent:
      d.ok = event.ParseFromString(payload);
      d.header = &event.header();
      d.detail = "kind=" + v1::EventKind_Name(event.kind()) +
                 (event.reason().empty() ? "" : " reason=" + event.reason());
      if (event.has_missing_samples())
        d.detail += " missing_samples=" + std::to_string(event.missing_samples());
      break;
    case transport::TopicKind::kStatus:
      d.ok = status.ParseFromString(payload);
      d.header = &status.header();
      d.detail = statusDetail();
      break;
    case transport::TopicKind::kXcal:
      d.ok = xcal.ParseFromString(payload);
      d.header = &xcal.header();
      d.detail = xcalDetail();
      break;
    case transport::TopicKind::kWaves:
      d.ok = waves.ParseFromString(payload);
      d.header = &waves.header();
      d.detail = "bins=" + std::to_string(waves.psd_trace_nt2_per_hz_size()) +
                 " analysed=" + std::to_string(waves.bin_size()) +
                 " b0=" + (waves.have_b0() ? "1" : "0");
      break;
    case transport::TopicKind::kNoise:
      d.ok = noise.ParseFromString(payload);
      d.header = &noise.header();
      d.detail = "bands=" + std::to_string(noise.bands_size()) +
                 " lines=" + std::to_string(noise.lines_size()) +
                 " flagged=" + (noise.flagged() ? "1" : "0");
      break;
    case transport::TopicKind::kUnknown:
      d.ok = false;
      break;
  }
  return d;
}

// Sequence accounting per topic, reported on stderr as it happens. Returns whether the message
// repeats the last sequence number (a late-joiner re-send).
bool accountSequence(TopicTrack& track, const std::string& topic, const v1::Header& header) {
  const std::uint64_t seq = header.sequence();
  if (!track.seen || track.runId != header.run_id()) {
    if (track.seen) {
      ++track.runChanges;
      std::fprintf(stderr, "staff tap: %s: new run %s (was %s)\n", topic.c_str(),
                   header.run_id().c_str(), track.runId.c_str());
    }
    track.seen = true;
    track.runId = header.run_id();
    track.nextIndex.reset();
    track.lastSequence = seq;
  } else if (seq == track.lastSequence + 1) {
    track.lastSequence = seq;
  } else if (seq == track.lastSequence) {
    ++track.repeats;
    return true;
  } else if (seq > track.lastSequence) {
    ++track.gaps;
    track.missing += seq - track.lastSequence - 1;
    std::fprintf(stderr,
                 "staff tap: %s: sequence gap %" PRIu64 " -> %" PRIu64 " (%" PRIu64 " missing)\n",
                 topic.c_str(), track.lastSequence, seq, seq - track.lastSequence - 1);
    track.lastSequence = seq;
  } else {
    ++track.backwards;
    std::fprintf(stderr, "staff tap: %s: sequence went back %" PRIu64 " -> %" PRIu64 "\n",
                 topic.c_str(), track.lastSequence, seq);
  }
  return false;
}

// first_sample_index per (spacecraft, topic): the topic names its spacecraft, and the header must
// agree, so tracking per topic is tracking per (spacecraft, topic).
void accountIndex(TopicTrack& track, const std::string& topic, const v1::Header& header,
                  std::uint64_t samples) {
  const std::uint64_t index = header.first_sample_index();
  if (track.nextIndex && index != *track.nextIndex) {
    ++track.indexDiscontinuities;
    std::fprintf(stderr,
                 "staff tap: %s: sc %u first_sample_index %" PRIu64 ", expected %" PRIu64
                 " (%+" PRId64 ")\n",
                 topic.c_str(), header.spacecraft(), index, *track.nextIndex,
                 static_cast<std::int64_t>(index - *track.nextIndex));
  }
  track.nextIndex = index + samples;
}

// --csv: one row per sample of the waveform block.
void printWaveformRows(CsvWriter& out, const std::string& topic, const v1::WaveformBlock& wf) {
  const v1::Header& header = wf.header();
  for (int i = 0; i < wf.bx_nt_size(); ++i) {
    out.field(std::string_view(topic))
        .field(static_cast<unsigned>(header.spacecraft()))
        .field(header.sequence())
        .field(header.first_sample_index() + static_cast<std::uint64_t>(i))
        .field(static_cast<std::int64_t>(i < wf.tt2000_ns_size() ? wf.tt2000_ns(i) : 0))
        .field(wf.bx_nt(i))
        .field(i < wf.by_nt_size() ? wf.by_nt(i) : std::nan(""))
        .field(i < wf.bz_nt_size() ? wf.bz_nt(i) : std::nan(""))
        .field(static_cast<unsigned>(i < wf.quality_size() ? wf.quality(i) : 0));
    out.endRow();
  }
}

// The message counts of a run of the receive loop.
struct TapTotals {
  std::uint64_t total = 0, malformed = 0, undecodable = 0;
};

// Receives the frames of one message (none if nothing arrived within 100 ms).
void receiveMessage(zmq::socket_t& sub, std::vector<std::string>& frames) {
  frames.clear();
  zmq_pollitem_t item{sub.handle(), 0, ZMQ_POLLIN, 0};
  if (zmq_poll(&item, 1, 100) <= 0) return;  // not zmq::poll: a stop signal's EINTR is no error
  zmq::message_t frame;
  bool more = true;
  while (more && sub.recv(frame, zmq::recv_flags::dontwait)) {
    frames.emplace_back(frame.data<char>(), frame.size());
    more = frame.more();
  }
}

// One [topic][payload] message: decoded, accounted and printed.
void handleMessage(const std::string& topic, const std::string& payload, const TapOptions& o,
                   TapDecoder& decoder, std::map<std::string, TopicTrack>& tracks,
                   TapTotals& totals, CsvWriter& out) {
  TopicTrack& track = tracks[topic];
  ++track.messages;
  const auto kind = transport::topicKind(topic);
  const Decoded d = decoder.decode(kind, payload);
  if (!d.ok || !d.header) {
    ++totals.undecodable;
    if (!o.csvMode) std::printf("%s undecodable bytes=%zu\n", topic.c_str(), payload.size());
    return;
  }
  const bool repeat = accountSequence(track, topic, *d.header);
  const bool waveform =
      kind == transport::TopicKind::kWaveformSr2 || kind == transport::TopicKind::kWaveformGse;
  if (waveform && !repeat) accountIndex(track, topic, *d.header, d.samples);
  if (o.csvMode) {
    if (waveform && !repeat) printWaveformRows(out, topic, decoder.wf);  // a re-send adds no rows
  } else {
    std::printf("%s %s %s bytes=%zu%s\n", topic.c_str(), headerText(*d.header).c_str(),
                d.detail.c_str(), payload.size(), repeat ? " repeat" : "");
    std::fflush(stdout);
  }
}

// The JSON summary of the end (stderr).
std::string summaryText(const TapOptions& o, const std::map<std::string, TopicTrack>& tracks,
                        const TapTotals& totals, double seconds) {
  std::uint64_t gaps = 0, missing = 0, discontinuities = 0;
  for (const auto& [topic, t] : tracks) {
    gaps += t.gaps;
    missing += t.missing;
    discontinuities += t.indexDiscontinuities;
  }
  JsonObject summary;
  summary.add("endpoint", o.endpoint)
      .add("messages", totals.total)
      .add("by_topic", perTopic(tracks, &TopicTrack::messages))
      .add("sequence_gaps", gaps)
      .add("missing_messages", missing)
      .add("index_discontinuities", discontinuities)
      .add("gaps_by_topic", perTopic(tracks, &TopicTrack::gaps))
      .add("missing_by_topic", perTopic(tracks, &TopicTrack::missing))
      .add("repeats_by_topic", perTopic(tracks, &TopicTrack::repeats))
      .add("backwards_by_topic", perTopic(tracks, &TopicTrack::backwards))
      .add("run_changes_by_topic", perTopic(tracks, &TopicTrack::runChanges))
      .add("index_discontinuities_by_topic", perTopic(tracks, &TopicTrack::indexDiscontinuities))
      .add("malformed", totals.malformed)
      .add("undecodable", totals.undecodable)
      .add("seconds", seconds);
  return summary.str();
}

}  // namespace

int tapCommand(int argc, char** argv) {
  Args args(argc, argv, 2, {"help", "csv"},
            {"topic", "count", "seconds", "curve-server-key", "curve-key"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  const TapOptions o = parseTapOptions(args);
  zmq::context_t ctx;
  zmq::socket_t sub(ctx, zmq::socket_type::sub);
  if (const int status = connectSubscriber(sub, o); status != 0) return status;
  installStopSignals();

  CsvWriter out(stdout);
  if (o.csvMode) out.raw("topic,sc,sequence,sample_index,tt2000_ns,bx_nt,by_nt,bz_nt,quality\n");
  std::map<std::string, TopicTrack> tracks;
  TapTotals totals;
  TapDecoder decoder;
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  std::vector<std::string> frames;
  while (!stopRequested() && (o.maxMessages == 0 || totals.total < o.maxMessages)) {
    if (o.seconds > 0 && std::chrono::duration<double>(Clock::now() - start).count() >= o.seconds)
      break;
    receiveMessage(sub, frames);
    if (frames.empty()) continue;
    ++totals.total;
    if (frames.size() != 2) {
      ++totals.malformed;
      std::fprintf(stderr, "staff tap: message of %zu frames (expected [topic][payload])\n",
                   frames.size());
      continue;
    }
    handleMessage(frames[0], frames[1], o, decoder, tracks, totals, out);
  }
  out.flush();
  sub.close();  // linger 0: nothing waits
  ctx.close();
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  std::fprintf(stderr, "%s\n", summaryText(o, tracks, totals, elapsed).c_str());
  return 0;
}

}  // namespace staff::cli
