// The daemon's Prometheus metrics (names fixed by issue 5) and the HTTP endpoints that expose them:
// GET /metrics (text format 0.0.4), /healthz (liveness), /readyz (readiness).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>

#include "config/MetricsConfig.hpp"
#include "telemetry/Packets.hpp"

namespace prometheus {
class Registry;
class Counter;
class Gauge;
class Histogram;
template <typename T>
class Family;
}  // namespace prometheus

namespace staff::transport {

class HttpServer;

// Why a message was dropped or ignored without a verdict on its content
// (staff_packets_dropped_total).
enum class DropReason : std::uint8_t {
  kIngestQueueFull = 0,     // the ingest queue (input -> decode) was full: dropped before decoding
  kPipelineQueueFull,       // the spacecraft's calibration queue was full: dropped before decoding
  kUnconfiguredSpacecraft,  // a valid packet of a spacecraft that is not configured: ignored
};
inline constexpr std::size_t kDropReasonCount = 3;
std::string_view dropReasonName(DropReason r);

// Stores a prometheus-cpp registry with every metric of issue 5, pointer caches to the time series
// of spacecraft 1..4 (created at construction so a scrape shows zeros, not absences), a readiness
// flag, and, unless disabled, an HttpServer. Series for other label values (a spacecraft outside
// 1..4, a topic not known in advance) are created on first use.
// Thread-safety: every method may be called from any thread concurrently. Counter and gauge updates
// are lock-free atomics on the hot paths; string-labelled series (topics, frames) take a mutex.
// The gauges spin period, B_perp, last packet time and receiving exist from the start for every
// configured spacecraft (MetricsConfig::spacecraft), NaN (receiving 0) until known, so that an
// alert sees a spacecraft that stayed silent since a restart. The process_* series (start time,
// CPU, resident and virtual memory, open and maximum file descriptors) are read from /proc at each
// scrape.
class Metrics {
 public:
  static constexpr int kMaxSpacecraft = 4;

  explicit Metrics(const MetricsConfig& config = {});
  ~Metrics();
  Metrics(const Metrics&) = delete;
  Metrics& operator=(const Metrics&) = delete;

  // staff_packets_received_total{sc,kind}: an accepted packet (kind science|sun_pulse|attitude).
  void packetReceived(int sc, telemetry::PacketKind kind);
  // staff_packets_rejected_total{reason,sc}, reason as telemetry::rejectReasonName, sc from the
  // packet or its APID when known, 0 when not (a header that cannot be read, an APID not mapped).
  // Series for every reason and sc 0..4 exist from the start.
  void packetRejected(telemetry::RejectReason reason, int sc = 0);
  // staff_time_steps_total{sc,kind}: a confirmed change of a stream's time base (ICD 8 v1.2: a
  // candidate and tracker.time_step_confirm_packets packets following on from it).
  void timeStep(int sc, telemetry::PacketKind kind);
  // staff_samples_decoded_total{sc}
  void samplesDecoded(int sc, std::uint64_t n);
  // staff_samples_published_total{sc,frame}; frame is the topic's frame, "sr2" or "gse".
  void samplesPublished(int sc, std::string_view frame, std::uint64_t n);
  // staff_segments_total{sc}
  void segmentStarted(int sc);
  // staff_missing_samples_total{sc}
  void missingSamples(int sc, std::uint64_t n);
  // staff_prepared_blocks_total{sc}: live deconvolver blocks computed from the part prepared in
  // idle time (StreamingDeconvolver::prepareNextBlock), the cheap path of a real-time packet.
  void preparedBlocks(int sc, std::uint64_t n);
  // staff_idle_flushes_total{sc}: a live segment ended because the spacecraft's science input was
  // silent for tracker.idle_flush_s (the end of a pass; docs/operations.md).
  void idleFlush(int sc);
  // staff_publish_dropped_total{topic}: messages missed by at least one subscriber, or not sent.
  void publishDropped(std::string_view topic, std::uint64_t n);
  // staff_connections_refused_total{socket="input"|"output"}: peers the CURVE ZAP handler refused.
  void connectionRefused(std::string_view socket);
  // staff_packets_dropped_total{reason,sc}: a message the daemon took in and then dropped or
  // ignored without a verdict on its content: reason "ingest_queue_full" (before decoding; sc from
  // the APID map, 0 when the APID is not mapped), "pipeline_queue_full" (before decoding: the
  // spacecraft's calibration queue was full), "unconfigured_spacecraft" (a valid packet of a
  // spacecraft not configured). Series for the three reasons and spacecraft 1..4 (and
  // ingest_queue_full sc 0) exist from the start.
  void packetDropped(DropReason reason, int sc);
  // staff_input_connections_total, staff_input_disconnects_total: peers of the ZeroMQ inputs
  // connected and lost (socket monitor). ZeroMQ cuts a peer that sends a message larger than
  // max_message_bytes: that shows up only here.
  // staff_input_peers{input}: peers connected to that input now (the same socket monitor).
  void inputConnected(std::string_view input = {});
  void inputDisconnected(std::string_view input = {});
  // Makes staff_input_peers{input} exist (0) before the first peer.
  void inputPeersKnown(std::string_view input);
  // staff_queue_bytes{queue="ingest"|"publish"} and {queue="pipeline",sc}: octets held in the
  // daemon's bounded queues (docs/operations.md, "Memory").
  void queueBytes(std::string_view queue, int sc, double bytes);
  // process_resident_memory_bytes: the daemon's resident set (VmRSS), refreshed by the status
  // thread.
  void residentMemory(double bytes);
  // staff_queue_depth{sc}: packets waiting in the ingest -> pipeline queue.
  void queueDepth(int sc, double depth);
  // staff_processing_latency_seconds: packet arrival to publication of its samples.
  void processingLatency(double seconds);
  // staff_spin_period_seconds{sc}
  void spinPeriod(int sc, double seconds);
  // staff_dc_spin_plane_field_tesla{sc} (the base unit: the value given in nT is exported x 1e-9)
  void dcBPerp(int sc, double nanotesla);
  // staff_spacecraft_receiving{sc}: 1 while the spacecraft's science input is live (from its first
  // accepted science packet until an idle flush, tracker.idle_flush_s), 0 before and after.
  void spacecraftReceiving(int sc, bool receiving);
  // staff_calibration_info{sc,rate,calibration_id} = 1: the calibration id that the messages of
  // that spacecraft and rate ("nbr", "hbr") carry in their header; a new id for the same sc and
  // rate replaces the old series (a SIGHUP reload, applied at a segment start).
  void calibrationInfo(int sc, std::string_view rate, const std::string& calibrationId);
  // staff_config_reloads_total{result="ok"|"failed"}: SIGHUP reloads of the configuration.
  void configReload(bool ok);
  // staff_last_packet_timestamp_seconds{sc}: wall-clock Unix time (UTC seconds) of the last
  // accepted packet.
  void lastPacketTimestamp(int sc, double unixSeconds);
  // staff_build_info{version,calibration_id} = 1; a new calibration id replaces the old series.
  void setCalibrationId(const std::string& calibrationId);
  // /readyz answers 200 once true, 503 while false (the start state); staff_ready is 1 or 0.
  void setReady(bool ready);
  bool ready() const { return ready_.load(std::memory_order_relaxed); }
  // The input journal cannot be written any more (sticky): staff_journal_write_failed = 1 and
  // /healthz answers 503 with `reason` (docs/journal.md).
  void journalWriteFailed(const std::string& reason);
  // staff_journal_packets_not_written_total: accepted packets the failed journal did not record.
  void journalPacketsNotWritten(std::uint64_t n);
  // A part of the daemon stopped working (sticky, the first reason is kept): /healthz answers 503
  // with `reason` (the publisher's socket failed: docs/operations.md).
  void setUnhealthy(const std::string& reason);
  bool healthy() const { return healthy_.load(std::memory_order_relaxed); }

  // The Prometheus text exposition of every metric (what GET /metrics returns).
  std::string scrape() const;
  // The HTTP port (the ephemeral one if the address said 0); 0 when HTTP is disabled.
  std::uint16_t boundPort() const;
  // For metrics beyond the fixed set (they appear in the same scrape).
  prometheus::Registry& registry() { return *registry_; }

  // Bucket upper bounds of staff_processing_latency_seconds: 0.1 ms to 10 s, 1-2.5-5 steps.
  static const std::vector<double>& latencyBuckets();

 private:
  using CounterFamily = prometheus::Family<prometheus::Counter>;
  using GaugeFamily = prometheus::Family<prometheus::Gauge>;
  using CounterCache = std::array<std::atomic<prometheus::Counter*>, kMaxSpacecraft + 1>;
  using GaugeCache = std::array<std::atomic<prometheus::Gauge*>, kMaxSpacecraft + 1>;
  using ScKindCache =
      std::array<std::array<std::atomic<prometheus::Counter*>, telemetry::kPacketKindCount>,
                 kMaxSpacecraft + 1>;

  static prometheus::Counter& bySc(CounterFamily& family, CounterCache& cache, int sc);
  static prometheus::Gauge& bySc(GaugeFamily& family, GaugeCache& cache, int sc);
  static prometheus::Counter& byScKind(CounterFamily& family, ScKindCache& cache, int sc,
                                       telemetry::PacketKind kind);
  prometheus::Counter& byTopic(std::string_view topic);
  prometheus::Counter& published(int sc, std::string_view frame);
  prometheus::Counter& dropped(DropReason reason, int sc);

  std::shared_ptr<prometheus::Registry> registry_;  // owns every family and series
  CounterFamily* received_;                         // staff_packets_received_total
  CounterFamily* rejected_;                         // staff_packets_rejected_total
  CounterFamily* decoded_;                          // staff_samples_decoded_total
  CounterFamily* published_;                        // staff_samples_published_total
  CounterFamily* segments_;                         // staff_segments_total
  CounterFamily* missing_;                          // staff_missing_samples_total
  CounterFamily* prepared_;                         // staff_prepared_blocks_total
  CounterFamily* idleFlushes_;                      // staff_idle_flushes_total
  CounterFamily* dropped_;                          // staff_publish_dropped_total
  CounterFamily* timeSteps_;                        // staff_time_steps_total
  CounterFamily* refusedFamily_;                    // staff_connections_refused_total
  prometheus::Counter* refusedInput_;               // {socket="input"}
  prometheus::Counter* refusedOutput_;              // {socket="output"}
  CounterFamily* droppedPackets_;                   // staff_packets_dropped_total
  prometheus::Counter* inputConnections_;           // staff_input_connections_total
  prometheus::Counter* inputDisconnects_;           // staff_input_disconnects_total
  GaugeFamily* queueBytes_;                         // staff_queue_bytes
  GaugeFamily* inputPeers_;                         // staff_input_peers
  GaugeFamily* receiving_;                          // staff_spacecraft_receiving
  GaugeFamily* calibrationInfo_;                    // staff_calibration_info
  std::map<std::pair<int, std::string>, prometheus::Gauge*> calibrationSeries_;  // (sc, rate)
  CounterFamily* reloads_;         // staff_config_reloads_total
  prometheus::Gauge* readyGauge_;  // staff_ready
  // process_* (refreshed from /proc at each scrape, under processMutex_)
  prometheus::Gauge* processStart_;
  prometheus::Gauge* processOpenFds_;
  prometheus::Gauge* processMaxFds_;
  prometheus::Gauge* processVirtual_;
  prometheus::Counter* processCpu_;
  mutable std::mutex processMutex_;
  mutable double processCpuCounted_ = 0.0;  // CPU seconds already added to processCpu_
  void refreshProcess() const;
  prometheus::Gauge& inputPeers(std::string_view input);
  std::map<std::string, prometheus::Gauge*, std::less<>>
      inputPeersByInput_;  // guarded by labelMutex_
  GaugeCache receivingBySc_{};
  prometheus::Gauge* residentMemory_;                         // process_resident_memory_bytes
  GaugeFamily* queueDepth_;                                   // staff_queue_depth
  prometheus::Family<prometheus::Histogram>* latencyFamily_;  // staff_processing_latency_seconds
  GaugeFamily* spinPeriod_;                                   // staff_spin_period_seconds
  GaugeFamily* bPerp_;                                        // staff_dc_spin_plane_field_tesla
  GaugeFamily* lastPacket_;                                   // staff_last_packet_timestamp_seconds
  GaugeFamily* buildInfo_;                                    // staff_build_info
  prometheus::Gauge* journalFailed_;                          // staff_journal_write_failed
  prometheus::Counter* journalNotWritten_;  // staff_journal_packets_not_written_total

  ScKindCache receivedBySc_, timeStepsBySc_;  // [sc][kind - 1], index 0 unused
  // [sc 0..4][reason], fixed; other sc on first use (rejectedOther_, under labelMutex_)
  std::array<std::array<prometheus::Counter*, telemetry::kRejectReasonCount>, kMaxSpacecraft + 1>
      rejectedByScReason_{};
  std::map<std::string, prometheus::Counter*, std::less<>> rejectedOther_;  // "reason/sc"

  CounterCache decodedBySc_, segmentsBySc_, missingBySc_, preparedBySc_;  // [sc], index 0 unused
  CounterCache idleFlushesBySc_;                                          // [sc], index 0 unused
  GaugeCache queueDepthBySc_, spinPeriodBySc_, bPerpBySc_, lastPacketBySc_;
  prometheus::Histogram* latency_;  // the one latency histogram

  mutable std::mutex labelMutex_;  // guards the two maps and build info
  std::map<std::string, prometheus::Counter*, std::less<>> droppedByTopic_;      // topic -> series
  std::map<std::string, prometheus::Counter*, std::less<>> publishedByScFrame_;  // "sc/frame"
  std::map<std::string, prometheus::Counter*, std::less<>>
      droppedByReasonSc_;  // "reason/sc", sc > 4
  std::array<std::array<prometheus::Counter*, kMaxSpacecraft + 1>, kDropReasonCount>
      droppedBySc_{};                                                         // fixed
  std::map<std::string, prometheus::Gauge*, std::less<>> queueBytesByQueue_;  // "queue/sc"
  prometheus::Gauge* buildInfoSeries_ = nullptr;  // current staff_build_info series
  std::string version_;                           // its version label

  std::atomic<bool> ready_{false};    // readiness for /readyz
  std::atomic<bool> healthy_{true};   // liveness for /healthz
  std::string unhealthyReason_;       // why not (guarded by labelMutex_)
  std::unique_ptr<HttpServer> http_;  // null when HTTP is disabled
};

}  // namespace staff::transport
