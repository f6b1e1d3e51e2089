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

}  // namespace

int tapCommand(int argc, char** argv) {
  Args args(argc, argv, 2, {"help", "csv"},
            {"topic", "count", "seconds", "curve-server-key", "curve-key"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  if (args.positionals().size() != 1) throw UsageError("give exactly one ENDPOINT");
  const std::string endpoint = args.positionals()[0];
  const double countArg = args.number("count", 0.0);
  if (countArg < 0 || countArg != std::floor(countArg))
    throw UsageError("--count needs a whole number");
  const auto maxMessages = static_cast<std::uint64_t>(countArg);
  const double seconds = args.number("seconds", 0.0);
  if (!(seconds >= 0.0)) throw UsageError("--seconds needs a positive number");
  const bool csvMode = args.flag("csv");
  auto prefixes = args.all("topic");
  if (prefixes.empty()) prefixes.push_back("");

  zmq::context_t ctx;
  zmq::socket_t sub(ctx, zmq::socket_type::sub);
  sub.set(zmq::sockopt::linger, 0);
  for (const auto& p : prefixes) sub.set(zmq::sockopt::subscribe, p);
  const auto serverKey = args.option("curve-server-key");
  const auto clientKey = args.option("curve-key");
  if (serverKey.has_value() != clientKey.has_value())
    throw UsageError("--curve-server-key and --curve-key go together");
  if (serverKey) {
    try {
      transport::applyCurveClient(sub.handle(), *serverKey, *clientKey);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "staff tap: %s\n", e.what());
      return 2;
    }
  }
  try {
    sub.connect(endpoint);
  } catch (const zmq::error_t& e) {
    std::fprintf(stderr, "staff tap: cannot connect %s: %s\n", endpoint.c_str(), e.what());
    return 1;
  }
  installStopSignals();

  CsvWriter out(stdout);
  if (csvMode) out.raw("topic,sc,sequence,sample_index,tt2000_ns,bx_nt,by_nt,bz_nt,quality\n");
  std::map<std::string, TopicTrack> tracks;
  std::uint64_t total = 0, malformed = 0, undecodable = 0;
  v1::WaveformBlock wf;
  v1::DcField dc;
  v1::Spectrum spectrum;
  v1::Event event;
  v1::Status status;
  v1::CrossCalibration xcal;
  v1::WavePolarisation waves;
  v1::NoiseFloor noise;
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  zmq::message_t frame;
  std::vector<std::string> frames;
  while (!stopRequested() && (maxMessages == 0 || total < maxMessages)) {
    if (seconds > 0 && std::chrono::duration<double>(Clock::now() - start).count() >= seconds)
      break;
    zmq_pollitem_t item{sub.handle(), 0, ZMQ_POLLIN, 0};
    if (zmq_poll(&item, 1, 100) <= 0) continue;  // not zmq::poll: a stop signal's EINTR is no error
    frames.clear();
    bool more = true;
    while (more && sub.recv(frame, zmq::recv_flags::dontwait)) {
      frames.emplace_back(frame.data<char>(), frame.size());
      more = frame.more();
    }
    if (frames.empty()) continue;
    ++total;
    if (frames.size() != 2) {
      ++malformed;
      std::fprintf(stderr, "staff tap: message of %zu frames (expected [topic][payload])\n",
                   frames.size());
      continue;
    }
    const std::string& topic = frames[0];
    const std::string& payload = frames[1];
    TopicTrack& track = tracks[topic];
    ++track.messages;

    const v1::Header* header = nullptr;
    std::string detail;
    std::uint64_t samples = 0;
    const auto kind = transport::topicKind(topic);
    bool ok = true;
    switch (kind) {
      case transport::TopicKind::kWaveformSr2:
      case transport::TopicKind::kWaveformGse:
        ok = wf.ParseFromString(payload);
        header = &wf.header();
        samples = static_cast<std::uint64_t>(wf.bx_nt_size());
        detail = "n=" + std::to_string(samples) + " frame=" + v1::Frame_Name(wf.frame()) +
                 " dc=" + (wf.dc_included() ? "1" : "0") +
                 " segment=" + std::to_string(wf.segment());
        break;
      case transport::TopicKind::kDcSr2: {
        ok = dc.ParseFromString(payload);
        header = &dc.header();
        char buf[160];
        std::snprintf(buf, sizeof buf,
                      "b_perp_nt=%.3f phase_deg=%.2f spin_period_s=%.4f quality=%u", dc.b_perp_nt(),
                      dc.phase_deg(), dc.spin_period_s(), dc.quality());
        detail = buf;
        break;
      }
      case transport::TopicKind::kSpectraSr2:
        ok = spectrum.ParseFromString(payload);
        header = &spectrum.header();
        detail = "bins=" + std::to_string(spectrum.frequency_hz_size()) +
                 " nfft=" + std::to_string(spectrum.nfft());
        break;
      case transport::TopicKind::kEvent:
        ok = event.ParseFromString(payload);
        header = &event.header();
        detail = "kind=" + v1::EventKind_Name(event.kind()) +
                 (event.reason().empty() ? "" : " reason=" + event.reason());
        if (event.has_missing_samples())
          detail += " missing_samples=" + std::to_string(event.missing_samples());
        break;
      case transport::TopicKind::kStatus: {
        ok = status.ParseFromString(payload);
        header = &status.header();
        char buf[160];
        std::snprintf(buf, sizeof buf,
                      "uptime_s=%.1f messages_offered=%" PRIu64 " packets_rejected=%" PRIu64,
                      status.uptime_s(), status.messages_offered(), status.packets_rejected());
        detail = buf;
        break;
      }
      case transport::TopicKind::kXcal: {
        ok = xcal.ParseFromString(payload);
        header = &xcal.header();
        detail =
            "dc=" + std::to_string(xcal.dc_size()) + " bands=" + std::to_string(xcal.bands_size());
        if (xcal.dc_statistics_size() > 0) {
          char buf[120];
          std::snprintf(buf, sizeof buf, " ratio_mean=%.6f phase_mean_deg=%.3f count=%" PRIu64,
                        xcal.dc_statistics(0).ratio_mean(), xcal.dc_statistics(0).phase_mean_deg(),
                        xcal.dc_statistics(0).ratio_count());
          detail += buf;
        }
        break;
      }
      case transport::TopicKind::kWaves:
        ok = waves.ParseFromString(payload);
        header = &waves.header();
        detail = "bins=" + std::to_string(waves.psd_trace_nt2_per_hz_size()) +
                 " analysed=" + std::to_string(waves.bin_size()) +
                 " b0=" + (waves.have_b0() ? "1" : "0");
        break;
      case transport::TopicKind::kNoise:
        ok = noise.ParseFromString(payload);
        header = &noise.header();
        detail = "bands=" + std::to_string(noise.bands_size()) +
                 " lines=" + std::to_string(noise.lines_size()) +
                 " flagged=" + (noise.flagged() ? "1" : "0");
        break;
      case transport::TopicKind::kUnknown:
        ok = false;
        break;
    }
    if (!ok || !header) {
      ++undecodable;
      if (!csvMode) std::printf("%s undecodable bytes=%zu\n", topic.c_str(), payload.size());
      continue;
    }

    // Sequence accounting per topic.
    const std::uint64_t seq = header->sequence();
    bool repeat = false;
    if (!track.seen || track.runId != header->run_id()) {
      if (track.seen) {
        ++track.runChanges;
        std::fprintf(stderr, "staff tap: %s: new run %s (was %s)\n", topic.c_str(),
                     header->run_id().c_str(), track.runId.c_str());
      }
      track.seen = true;
      track.runId = header->run_id();
      track.nextIndex.reset();
      track.lastSequence = seq;
    } else if (seq == track.lastSequence + 1) {
      track.lastSequence = seq;
    } else if (seq == track.lastSequence) {
      ++track.repeats;
      repeat = true;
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
    const bool waveform =
        kind == transport::TopicKind::kWaveformSr2 || kind == transport::TopicKind::kWaveformGse;
    if (waveform && !repeat) {
      // first_sample_index per (spacecraft, topic): the topic names its spacecraft, and the
      // header must agree, so tracking per topic is tracking per (spacecraft, topic).
      const std::uint64_t index = header->first_sample_index();
      if (track.nextIndex && index != *track.nextIndex) {
        ++track.indexDiscontinuities;
        std::fprintf(stderr,
                     "staff tap: %s: sc %u first_sample_index %" PRIu64 ", expected %" PRIu64
                     " (%+" PRId64 ")\n",
                     topic.c_str(), header->spacecraft(), index, *track.nextIndex,
                     static_cast<std::int64_t>(index - *track.nextIndex));
      }
      track.nextIndex = index + samples;
    }

    if (csvMode) {
      if (!waveform || repeat) continue;  // each sample once: a re-send adds no rows
      for (int i = 0; i < wf.bx_nt_size(); ++i) {
        out.field(std::string_view(topic))
            .field(static_cast<unsigned>(header->spacecraft()))
            .field(seq)
            .field(header->first_sample_index() + static_cast<std::uint64_t>(i))
            .field(static_cast<std::int64_t>(i < wf.tt2000_ns_size() ? wf.tt2000_ns(i) : 0))
            .field(wf.bx_nt(i))
            .field(i < wf.by_nt_size() ? wf.by_nt(i) : std::nan(""))
            .field(i < wf.bz_nt_size() ? wf.bz_nt(i) : std::nan(""))
            .field(static_cast<unsigned>(i < wf.quality_size() ? wf.quality(i) : 0));
        out.endRow();
      }
    } else {
      std::printf("%s %s %s bytes=%zu%s\n", topic.c_str(), headerText(*header).c_str(),
                  detail.c_str(), payload.size(), repeat ? " repeat" : "");
      std::fflush(stdout);
    }
  }
  out.flush();
  sub.close();  // linger 0: nothing waits
  ctx.close();

  std::uint64_t gaps = 0, missing = 0, discontinuities = 0;
  for (const auto& [topic, t] : tracks) {
    gaps += t.gaps;
    missing += t.missing;
    discontinuities += t.indexDiscontinuities;
  }
  JsonObject summary;
  summary.add("endpoint", endpoint)
      .add("messages", total)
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
      .add("malformed", malformed)
      .add("undecodable", undecodable)
      .add("seconds", std::chrono::duration<double>(Clock::now() - start).count());
  std::fprintf(stderr, "%s\n", summary.str().c_str());
  return 0;
}

}  // namespace staff::cli
