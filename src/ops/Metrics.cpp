// Prometheus metrics of staffd (issue 5) and their HTTP exposition.
#include "ops/Metrics.hpp"

#include <prometheus/counter.h>
#include <prometheus/family.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>
#include <prometheus/text_serializer.h>
#include <sys/resource.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>

#include "config/Topics.hpp"
#include "ops/HttpServer.hpp"
#include "staff/v1/config.pb.h"

#ifndef STAFF_VERSION
#define STAFF_VERSION "unknown"
#endif

namespace staff::transport {
namespace {

constexpr telemetry::PacketKind kKinds[] = {
    telemetry::PacketKind::kScience, telemetry::PacketKind::kSunPulse,
    telemetry::PacketKind::kAttitude, telemetry::PacketKind::kFgm};
constexpr std::string_view kPublishedFrames[] = {"sr2", "gse"};
constexpr std::string_view kDropReasonNames[] = {"ingest_queue_full", "pipeline_queue_full",
                                                 "unconfigured_spacecraft"};

std::size_t kindIndex(telemetry::PacketKind k) {
  return static_cast<std::size_t>(k) - 1;
}
bool knownSc(int sc) {
  return sc >= 1 && sc <= Metrics::kMaxSpacecraft;
}
double asDouble(std::uint64_t n) {
  return static_cast<double>(n);
}
std::string scFrameKey(int sc, std::string_view frame) {
  return std::to_string(sc) + "/" + std::string(frame);
}

}  // namespace

std::string_view dropReasonName(DropReason r) {
  return kDropReasonNames[static_cast<std::size_t>(r)];
}

const std::vector<double>& Metrics::latencyBuckets() {
  // Dense from 1 to 10 ms, where a live packet's processing lies and the 5 ms target of
  // docs/performance.md is: histogram_quantile interpolates linearly inside a bucket, and one 5-10
  // ms bucket turned a true p99 of 6.1 ms into 9.6 ms. Coarse beyond, up to a replay's seconds.
  static const std::vector<double> buckets{1e-4, 2.5e-4, 5e-4, 1e-3, 1.5e-3, 2e-3,   2.5e-3, 3e-3,
                                           4e-3, 5e-3,   6e-3, 8e-3, 1e-2,   1.5e-2, 2.5e-2, 5e-2,
                                           0.1,  0.25,   0.5,  1.0,  2.5,    5.0,    10.0};
  return buckets;
}

// Long: one registration per metric family (name, help, labels) and the series made from start;
// a list, not logic (the metric table in docs/operations.md).
Metrics::Metrics(const MetricsConfig& config)
    : registry_(std::make_shared<prometheus::Registry>()) {
  auto& reg = *registry_;
  received_ = &prometheus::BuildCounter()
                   .Name("staff_packets_received_total")
                   .Help("Packets accepted by the telemetry front end, by spacecraft and kind")
                   .Register(reg);
  rejected_ = &prometheus::BuildCounter()
                   .Name("staff_packets_rejected_total")
                   .Help("Packets rejected, by reason (ICD 8)")
                   .Register(reg);
  decoded_ = &prometheus::BuildCounter()
                  .Name("staff_samples_decoded_total")
                  .Help("Vector samples decoded from accepted science packets")
                  .Register(reg);
  published_ = &prometheus::BuildCounter()
                    .Name("staff_samples_published_total")
                    .Help("Calibrated vector samples published, by spacecraft and frame")
                    .Register(reg);
  segments_ = &prometheus::BuildCounter()
                   .Name("staff_segments_total")
                   .Help("Science segments started (start, gap, sequence jump, rate change)")
                   .Register(reg);
  missing_ = &prometheus::BuildCounter()
                  .Name("staff_missing_samples_total")
                  .Help("Vector samples missing in gaps of the science stream")
                  .Register(reg);
  prepared_ =
      &prometheus::BuildCounter()
           .Name("staff_prepared_blocks_total")
           .Help("Live deconvolver blocks computed from the part prepared while the input was idle")
           .Register(reg);
  idleFlushes_ =
      &prometheus::BuildCounter()
           .Name("staff_idle_flushes_total")
           .Help(
               "Live segments ended because the spacecraft's science input was silent for "
               "tracker.idle_flush_s (the end of a pass)")
           .Register(reg);
  timeSteps_ = &prometheus::BuildCounter()
                    .Name("staff_time_steps_total")
                    .Help(
                        "Confirmed changes of a stream's time base (ICD 8 v1.2: the on-board clock "
                        "stepped), by spacecraft and kind")
                    .Register(reg);
  dropped_ = &prometheus::BuildCounter()
                  .Name("staff_publish_dropped_total")
                  .Help("Messages missed by at least one subscriber or not sent, by topic")
                  .Register(reg);
  refusedFamily_ =
      &prometheus::BuildCounter()
           .Name("staff_connections_refused_total")
           .Help("Peers refused by CURVE authentication (ZAP: key not allowed), by socket")
           .Register(reg);
  refusedInput_ = &refusedFamily_->Add({{"socket", "input"}});
  refusedOutput_ = &refusedFamily_->Add({{"socket", "output"}});
  droppedPackets_ = &prometheus::BuildCounter()
                         .Name("staff_packets_dropped_total")
                         .Help(
                             "Messages taken in and dropped or ignored without a verdict on their "
                             "content, by reason and spacecraft")
                         .Register(reg);
  auto& connections = prometheus::BuildCounter()
                          .Name("staff_input_connections_total")
                          .Help("Peers connected to the ZeroMQ inputs")
                          .Register(reg);
  inputConnections_ = &connections.Add({});
  auto& disconnects = prometheus::BuildCounter()
                          .Name("staff_input_disconnects_total")
                          .Help(
                              "Peers of the ZeroMQ inputs lost, including those cut for a message "
                              "above max_message_bytes")
                          .Register(reg);
  inputDisconnects_ = &disconnects.Add({});
  queueBytes_ = &prometheus::BuildGauge()
                     .Name("staff_queue_bytes")
                     .Help(
                         "Octets held in the daemon's bounded queues (ingest, pipeline per "
                         "spacecraft, publish)")
                     .Register(reg);
  auto& rss = prometheus::BuildGauge()
                  .Name("process_resident_memory_bytes")
                  .Help("Resident memory of the daemon (VmRSS)")
                  .Register(reg);
  residentMemory_ = &rss.Add({});
  queueDepth_ = &prometheus::BuildGauge()
                     .Name("staff_queue_depth")
                     .Help("Packets waiting in the ingest to pipeline queue")
                     .Register(reg);
  latencyFamily_ = &prometheus::BuildHistogram()
                        .Name("staff_processing_latency_seconds")
                        .Help("Packet arrival to publication of its samples")
                        .Register(reg);
  spinPeriod_ = &prometheus::BuildGauge()
                     .Name("staff_spin_period_seconds")
                     .Help("Spin period from the sun pulses")
                     .Register(reg);
  // Base unit tesla (Prometheus convention); not "staff_dc_b_perp_*": promtool's lint reads the
  // name token "b" as an abbreviated unit (bytes) and fails the exposition.
  bPerp_ = &prometheus::BuildGauge()
                .Name("staff_dc_spin_plane_field_tesla")
                .Help("Spin-plane DC field magnitude B_perp (tesla; the messages carry nT)")
                .Register(reg);
  receiving_ = &prometheus::BuildGauge()
                    .Name("staff_spacecraft_receiving")
                    .Help(
                        "1 while the spacecraft's science input is live (first packet until an "
                        "idle flush), else 0")
                    .Register(reg);
  reloads_ = &prometheus::BuildCounter()
                  .Name("staff_config_reloads_total")
                  .Help(
                      "Configuration reloads (SIGHUP) by result: ok, or failed (the daemon kept "
                      "the configuration it had)")
                  .Register(reg);
  reloads_->Add({{"result", "ok"}});
  reloads_->Add({{"result", "failed"}});
  calibrationInfo_ = &prometheus::BuildGauge()
                          .Name("staff_calibration_info")
                          .Help(
                              "Constant 1, labelled with the calibration id the messages of each "
                              "spacecraft and rate carry")
                          .Register(reg);
  readyGauge_ =
      &prometheus::BuildGauge()
           .Name("staff_ready")
           .Help("1 while /readyz answers 200 (sockets bound, pipelines prepared), else 0")
           .Register(reg)
           .Add({});
  inputPeers_ = &prometheus::BuildGauge()
                     .Name("staff_input_peers")
                     .Help("Peers connected to each ZeroMQ input now (socket monitor)")
                     .Register(reg);
  processStart_ = &prometheus::BuildGauge()
                       .Name("process_start_time_seconds")
                       .Help("Start time of the process since the Unix epoch in seconds")
                       .Register(reg)
                       .Add({});
  processOpenFds_ = &prometheus::BuildGauge()
                         .Name("process_open_fds")
                         .Help("Number of open file descriptors")
                         .Register(reg)
                         .Add({});
  processMaxFds_ = &prometheus::BuildGauge()
                        .Name("process_max_fds")
                        .Help("Maximum number of open file descriptors (RLIMIT_NOFILE soft limit)")
                        .Register(reg)
                        .Add({});
  processVirtual_ = &prometheus::BuildGauge()
                         .Name("process_virtual_memory_bytes")
                         .Help("Virtual memory size in bytes")
                         .Register(reg)
                         .Add({});
  processCpu_ = &prometheus::BuildCounter()
                     .Name("process_cpu_seconds_total")
                     .Help("Total user and system CPU time spent in seconds")
                     .Register(reg)
                     .Add({});
  lastPacket_ = &prometheus::BuildGauge()
                     .Name("staff_last_packet_timestamp_seconds")
                     .Help(
                         "Wall-clock time (Unix seconds) at which the last packet of the "
                         "spacecraft was accepted")
                     .Register(reg);
  buildInfo_ = &prometheus::BuildGauge()
                    .Name("staff_build_info")
                    .Help("Constant 1, labelled with the version and the calibration id in use")
                    .Register(reg);
  journalFailed_ = &prometheus::BuildGauge()
                        .Name("staff_journal_write_failed")
                        .Help(
                            "1 once the input journal could not be written (sticky): a crash now "
                            "starts a new run")
                        .Register(reg)
                        .Add({});
  journalNotWritten_ =
      &prometheus::BuildCounter()
           .Name("staff_journal_packets_not_written_total")
           .Help("Accepted packets that the input journal did not record after a write failure")
           .Register(reg)
           .Add({});

  for (int sc = 1; sc <= kMaxSpacecraft; ++sc) {
    const std::string s = std::to_string(sc);
    for (auto k : kKinds) {
      receivedBySc_[sc][kindIndex(k)] =
          &received_->Add({{"sc", s}, {"kind", std::string(telemetry::packetKindName(k))}});
      timeStepsBySc_[sc][kindIndex(k)] =
          &timeSteps_->Add({{"sc", s}, {"kind", std::string(telemetry::packetKindName(k))}});
    }
    decodedBySc_[sc] = &decoded_->Add({{"sc", s}});
    segmentsBySc_[sc] = &segments_->Add({{"sc", s}});
    missingBySc_[sc] = &missing_->Add({{"sc", s}});
    preparedBySc_[sc] = &prepared_->Add({{"sc", s}});
    idleFlushesBySc_[sc] = &idleFlushes_->Add({{"sc", s}});
    queueDepthBySc_[sc] = &queueDepth_->Add({{"sc", s}});
    for (auto f : kPublishedFrames) published(sc, f);
  }
  // The gauges of the configured spacecraft, unknown (NaN) until set; receiving 0.
  std::vector<int> configured = config.spacecraft;
  if (configured.empty())
    for (int sc = 1; sc <= kMaxSpacecraft; ++sc) configured.push_back(sc);
  for (const int sc : configured) {
    const double unknown = std::numeric_limits<double>::quiet_NaN();
    bySc(*spinPeriod_, spinPeriodBySc_, sc).Set(unknown);
    bySc(*bPerp_, bPerpBySc_, sc).Set(unknown);
    bySc(*lastPacket_, lastPacketBySc_, sc).Set(unknown);
    bySc(*receiving_, receivingBySc_, sc).Set(0.0);
  }
  // Every reason for spacecraft 1..4, and sc 0 (APID not mapped) for the one reason that can have
  // it.
  for (std::size_t r = 0; r < kDropReasonCount; ++r)
    for (int sc = 0; sc <= kMaxSpacecraft; ++sc)
      if (sc > 0 || r == static_cast<std::size_t>(DropReason::kIngestQueueFull))
        droppedBySc_[r][static_cast<std::size_t>(sc)] = &droppedPackets_->Add(
            {{"reason", std::string(kDropReasonNames[r])}, {"sc", std::to_string(sc)}});
  queueBytes("ingest", 0, 0.0);
  queueBytes("publish", 0, 0.0);
  for (int sc = 0; sc <= kMaxSpacecraft; ++sc)
    for (std::size_t r = 0; r < telemetry::kRejectReasonCount; ++r)
      rejectedByScReason_[static_cast<std::size_t>(sc)][r] = &rejected_->Add(
          {{"reason",
            std::string(telemetry::rejectReasonName(static_cast<telemetry::RejectReason>(r)))},
           {"sc", std::to_string(sc)}});
  for (const auto& topic : standardTopics(kMaxSpacecraft)) byTopic(topic);
  latency_ = &latencyFamily_->Add({}, latencyBuckets());
  version_ = config.version.empty() ? std::string(STAFF_VERSION) : config.version;
  setCalibrationId(config.calibrationId);

  if (config.http == HttpEndpoint::kServe) {
    std::map<std::string, HttpHandler> routes;
    routes["/metrics"] = [this] {
      return HttpResponse{200, "text/plain; version=0.0.4; charset=utf-8", scrape()};
    };
    routes["/healthz"] = [this] {
      if (healthy()) return HttpResponse{200, "text/plain; charset=utf-8", "ok\n"};
      std::lock_guard lock(labelMutex_);
      return HttpResponse{503, "text/plain; charset=utf-8",
                          "unhealthy: " + unhealthyReason_ + "\n"};
    };
    routes["/readyz"] = [this] {
      return ready() ? HttpResponse{200, "text/plain; charset=utf-8", "ready\n"}
                     : HttpResponse{503, "text/plain; charset=utf-8", "not ready\n"};
    };
    http_ = std::make_unique<HttpServer>(config.address, std::move(routes));
  }
}

Metrics::~Metrics() = default;  // the HTTP server stops first (declared last)

prometheus::Counter& Metrics::bySc(CounterFamily& family, CounterCache& cache, int sc) {
  if (!knownSc(sc)) return family.Add({{"sc", std::to_string(sc)}});
  return *cache[static_cast<std::size_t>(sc)].load(std::memory_order_relaxed);
}

prometheus::Gauge& Metrics::bySc(GaugeFamily& family, GaugeCache& cache, int sc) {
  if (!knownSc(sc)) return family.Add({{"sc", std::to_string(sc)}});
  auto& slot = cache[static_cast<std::size_t>(sc)];
  prometheus::Gauge* g = slot.load(std::memory_order_acquire);
  if (!g) {
    // Family::Add returns the existing series for equal labels, so two racing threads agree.
    g = &family.Add({{"sc", std::to_string(sc)}});
    slot.store(g, std::memory_order_release);
  }
  return *g;
}

prometheus::Counter& Metrics::byTopic(std::string_view topic) {
  std::lock_guard lock(labelMutex_);
  auto it = droppedByTopic_.find(topic);
  if (it == droppedByTopic_.end())
    it =
        droppedByTopic_.emplace(std::string(topic), &dropped_->Add({{"topic", std::string(topic)}}))
            .first;
  return *it->second;
}

prometheus::Counter& Metrics::published(int sc, std::string_view frame) {
  const std::string key = scFrameKey(sc, frame);
  std::lock_guard lock(labelMutex_);
  auto it = publishedByScFrame_.find(key);
  if (it == publishedByScFrame_.end())
    it = publishedByScFrame_
             .emplace(key,
                      &published_->Add({{"sc", std::to_string(sc)}, {"frame", std::string(frame)}}))
             .first;
  return *it->second;
}

prometheus::Counter& Metrics::byScKind(CounterFamily& family, ScKindCache& cache, int sc,
                                       telemetry::PacketKind kind) {
  if (!knownSc(sc))
    return family.Add(
        {{"sc", std::to_string(sc)}, {"kind", std::string(telemetry::packetKindName(kind))}});
  return *cache[static_cast<std::size_t>(sc)][kindIndex(kind)].load(std::memory_order_relaxed);
}

void Metrics::packetReceived(int sc, telemetry::PacketKind kind) {
  byScKind(*received_, receivedBySc_, sc, kind).Increment();
}

void Metrics::timeStep(int sc, telemetry::PacketKind kind) {
  byScKind(*timeSteps_, timeStepsBySc_, sc, kind).Increment();
}

void Metrics::packetRejected(telemetry::RejectReason reason, int sc) {
  const auto r = static_cast<std::size_t>(reason);
  if (sc >= 0 && sc <= kMaxSpacecraft) {
    rejectedByScReason_[static_cast<std::size_t>(sc)][r]->Increment();
    return;
  }
  const std::string name(telemetry::rejectReasonName(reason));
  const std::string key = name + "/" + std::to_string(sc);
  std::lock_guard lock(labelMutex_);
  auto it = rejectedOther_.find(key);
  if (it == rejectedOther_.end())
    it =
        rejectedOther_.emplace(key, &rejected_->Add({{"reason", name}, {"sc", std::to_string(sc)}}))
            .first;
  it->second->Increment();
}

void Metrics::samplesDecoded(int sc, std::uint64_t n) {
  bySc(*decoded_, decodedBySc_, sc).Increment(asDouble(n));
}
void Metrics::samplesPublished(int sc, std::string_view frame, std::uint64_t n) {
  published(sc, frame).Increment(asDouble(n));
}
void Metrics::segmentStarted(int sc) {
  bySc(*segments_, segmentsBySc_, sc).Increment();
}
void Metrics::missingSamples(int sc, std::uint64_t n) {
  bySc(*missing_, missingBySc_, sc).Increment(asDouble(n));
}
void Metrics::idleFlush(int sc) {
  bySc(*idleFlushes_, idleFlushesBySc_, sc).Increment();
}
void Metrics::preparedBlocks(int sc, std::uint64_t n) {
  bySc(*prepared_, preparedBySc_, sc).Increment(asDouble(n));
}
void Metrics::publishDropped(std::string_view topic, std::uint64_t n) {
  byTopic(topic).Increment(asDouble(n));
}

void Metrics::connectionRefused(std::string_view socket) {
  (socket == "output" ? refusedOutput_ : refusedInput_)->Increment();
}
prometheus::Counter& Metrics::dropped(DropReason reason, int sc) {
  const auto r = static_cast<std::size_t>(reason);
  if (sc >= 0 && sc <= kMaxSpacecraft)
    if (prometheus::Counter* c = droppedBySc_[r][static_cast<std::size_t>(sc)]) return *c;
  const std::string key = std::string(kDropReasonNames[r]) + "/" + std::to_string(sc);
  std::lock_guard lock(labelMutex_);
  auto it = droppedByReasonSc_.find(key);
  if (it == droppedByReasonSc_.end())
    it = droppedByReasonSc_
             .emplace(key, &droppedPackets_->Add({{"reason", std::string(kDropReasonNames[r])},
                                                  {"sc", std::to_string(sc)}}))
             .first;
  return *it->second;
}

void Metrics::packetDropped(DropReason reason, int sc) {
  dropped(reason, sc).Increment();
}

prometheus::Gauge& Metrics::inputPeers(std::string_view input) {
  std::lock_guard lock(labelMutex_);
  auto it = inputPeersByInput_.find(input);
  if (it == inputPeersByInput_.end())
    it = inputPeersByInput_
             .emplace(std::string(input), &inputPeers_->Add({{"input", std::string(input)}}))
             .first;
  return *it->second;
}

void Metrics::inputPeersKnown(std::string_view input) {
  inputPeers(input);
}

void Metrics::inputConnected(std::string_view input) {
  inputConnections_->Increment();
  if (!input.empty()) inputPeers(input).Increment();
}
void Metrics::inputDisconnected(std::string_view input) {
  inputDisconnects_->Increment();
  if (!input.empty()) inputPeers(input).Decrement();
}

void Metrics::queueBytes(std::string_view queue, int sc, double bytes) {
  const std::string key = std::string(queue) + "/" + std::to_string(sc);
  prometheus::Gauge* g = nullptr;
  {
    std::lock_guard lock(labelMutex_);
    auto it = queueBytesByQueue_.find(key);
    if (it == queueBytesByQueue_.end()) {
      prometheus::Labels labels{{"queue", std::string(queue)}};
      if (sc > 0) labels.emplace("sc", std::to_string(sc));
      it = queueBytesByQueue_.emplace(key, &queueBytes_->Add(labels)).first;
    }
    g = it->second;
  }
  g->Set(bytes);
}

void Metrics::residentMemory(double bytes) {
  residentMemory_->Set(bytes);
}

void Metrics::queueDepth(int sc, double depth) {
  bySc(*queueDepth_, queueDepthBySc_, sc).Set(depth);
}
void Metrics::processingLatency(double seconds) {
  latency_->Observe(seconds);
}
void Metrics::spinPeriod(int sc, double seconds) {
  bySc(*spinPeriod_, spinPeriodBySc_, sc).Set(seconds);
}
void Metrics::dcBPerp(int sc, double nanotesla) {
  bySc(*bPerp_, bPerpBySc_, sc).Set(nanotesla * 1e-9);
}
void Metrics::spacecraftReceiving(int sc, bool receiving) {
  bySc(*receiving_, receivingBySc_, sc).Set(receiving ? 1.0 : 0.0);
}
void Metrics::calibrationInfo(int sc, std::string_view rate, const std::string& calibrationId) {
  std::lock_guard lock(labelMutex_);
  prometheus::Gauge*& series = calibrationSeries_[{sc, std::string(rate)}];
  if (series) calibrationInfo_->Remove(series);
  series = &calibrationInfo_->Add(
      {{"sc", std::to_string(sc)}, {"rate", std::string(rate)}, {"calibration_id", calibrationId}});
  series->Set(1.0);
}
void Metrics::configReload(bool ok) {
  reloads_->Add({{"result", ok ? "ok" : "failed"}}).Increment();
}
void Metrics::lastPacketTimestamp(int sc, double unixSeconds) {
  bySc(*lastPacket_, lastPacketBySc_, sc).Set(unixSeconds);
}

void Metrics::setCalibrationId(const std::string& calibrationId) {
  std::lock_guard lock(labelMutex_);
  if (buildInfoSeries_) buildInfo_->Remove(buildInfoSeries_);
  buildInfoSeries_ = &buildInfo_->Add({{"version", version_}, {"calibration_id", calibrationId}});
  buildInfoSeries_->Set(1.0);
}

void Metrics::setReady(bool ready) {
  ready_.store(ready, std::memory_order_relaxed);
  readyGauge_->Set(ready ? 1.0 : 0.0);
}

void Metrics::journalWriteFailed(const std::string& reason) {
  journalFailed_->Set(1.0);
  {
    std::lock_guard lock(labelMutex_);
    unhealthyReason_ = "journal write failed: " + reason;
  }
  healthy_.store(false, std::memory_order_relaxed);
}

void Metrics::setUnhealthy(const std::string& reason) {
  {
    std::lock_guard lock(labelMutex_);
    if (unhealthyReason_.empty()) unhealthyReason_ = reason;
  }
  healthy_.store(false, std::memory_order_relaxed);
}

void Metrics::journalPacketsNotWritten(std::uint64_t n) {
  journalNotWritten_->Increment(asDouble(n));
}

// The process_* series from /proc (Linux; the names and meanings of the Prometheus client
// libraries' process collector). A field that cannot be read leaves its series as it was.
void Metrics::refreshProcess() const {
  std::lock_guard lock(processMutex_);
  const double ticks = static_cast<double>(::sysconf(_SC_CLK_TCK));
  const double page = static_cast<double>(::sysconf(_SC_PAGESIZE));
  std::ifstream statFile("/proc/self/stat");
  std::string stat((std::istreambuf_iterator<char>(statFile)), std::istreambuf_iterator<char>());
  // Fields after the command (which may hold spaces) in ")": state is field 3.
  const auto close = stat.rfind(')');
  if (close != std::string::npos && ticks > 0) {
    std::istringstream f(stat.substr(close + 2));
    std::vector<std::string> v;
    for (std::string x; f >> x;) v.push_back(x);
    // v[0] is field 3: utime 14, stime 15, starttime 22, vsize 23, rss 24.
    if (v.size() >= 22) {
      const double cpu = (std::stod(v[11]) + std::stod(v[12])) / ticks;
      if (cpu > processCpuCounted_) {
        processCpu_->Increment(cpu - processCpuCounted_);
        processCpuCounted_ = cpu;
      }
      processVirtual_->Set(std::stod(v[20]));
      residentMemory_->Set(std::stod(v[21]) * page);
      std::ifstream procStat("/proc/stat");
      for (std::string key; procStat >> key;) {
        if (key == "btime") {
          double boot = 0;
          if (procStat >> boot) processStart_->Set(boot + std::stod(v[19]) / ticks);
          break;
        }
        procStat.ignore(std::numeric_limits<std::streamsize>::max(), '\n');
      }
    }
  }
  std::error_code ec;
  std::size_t fds = 0;
  for (auto it = std::filesystem::directory_iterator("/proc/self/fd", ec);
       !ec && it != std::filesystem::directory_iterator(); it.increment(ec))
    ++fds;
  if (!ec) processOpenFds_->Set(static_cast<double>(fds));
  rlimit lim{};
  if (::getrlimit(RLIMIT_NOFILE, &lim) == 0 && lim.rlim_cur != RLIM_INFINITY)
    processMaxFds_->Set(static_cast<double>(lim.rlim_cur));
}

std::string Metrics::scrape() const {
  refreshProcess();
  return prometheus::TextSerializer().Serialize(registry_->Collect());
}

std::uint16_t Metrics::boundPort() const {
  return http_ ? http_->port() : 0;
}

}  // namespace staff::transport
