// staffd composition: builds the services and the parts (IngestStage, one SpacecraftWorker per
// spacecraft, StatusReporter) for the run mode (LiveMode, ReplayMode), runs their threads and
// ends the run in order.
#include "daemon/Daemon.hpp"

#include <chrono>
#include <latch>
#include <mutex>
#include <random>
#include <thread>

#include "calibration/Fft.hpp"
#include "daemon/ConfigReload.hpp"
#include "daemon/ControlService.hpp"
#include "daemon/IngestStage.hpp"
#include "daemon/LiveMode.hpp"
#include "daemon/ReplayMode.hpp"
#include "daemon/SpacecraftWorker.hpp"
#include "daemon/StatusReporter.hpp"
#include "journal/ReplayController.hpp"
#include "net/ControlServer.hpp"

namespace staff::transport {
namespace {

std::string randomRunId() {
  std::random_device rd;
  const std::uint64_t v = (static_cast<std::uint64_t>(rd()) << 32) ^ rd();
  return calibration::hex64(v);
}

std::unique_ptr<RunMode> makeRunMode(DaemonOptions& opt) {
  if (opt.replayFile)
    return std::make_unique<ReplayMode>(*opt.replayFile, opt.replay, opt.inputPolicy);
  return std::make_unique<LiveMode>();
}

}  // namespace

struct Daemon::Impl {
  DaemonContext ctx;
  std::vector<std::unique_ptr<SpacecraftWorker>> workers;  // one per configured spacecraft
  std::unique_ptr<IngestStage> ingest;
  std::unique_ptr<StatusReporter> reporter;

  std::vector<std::thread> inputThreads, workerThreads;
  std::thread decodeThread, statusThread;
  // control.endpoint (docs/operations.md, "Replay control"): its own thread; declared last, so
  // destroyed (thread joined) first.
  std::unique_ptr<ControlServer> control;

  std::function<DaemonConfig()> reloadConfig;                  // DaemonOptions::reloadConfig
  std::mutex reloadMu;                                         // one reload at a time
  std::map<int, std::pair<std::string, std::string>> offered;  // sc -> ids of the last offer

  void openServices(DaemonOptions& opt);
  void openJournal();
  void buildParts();
  void openControl();
  void startThreads(std::latch& prepared);
  void startInputs();
  void waitForInput();
  void joinAll();
  int finish();
  void offerCalibrations(const DaemonCalibrations& cals);
  // Writes the FFTW wisdom file when something new was planned (calibration::exportWisdomFile).
  void saveWisdom() {
    const auto r = calibration::exportWisdomFile(ctx.config.fftWisdomFile);
    if (r.written || r.failed)
      ctx.log->log(r.failed ? LogLevel::kWarning : LogLevel::kInfo, "fftw_wisdom",
                   {{"detail", r.message}});
  }
};

// The run mode, the calibrations (the same loading and checks as staffd --check-config,
// DaemonCalibrations.hpp), the log, the FFTW wisdom, the metrics and the publisher.
void Daemon::Impl::openServices(DaemonOptions& opt) {
  ctx.mode = makeRunMode(opt);
  ctx.config = std::move(opt.config);
  ctx.version = std::move(opt.version);
  ctx.beforeWorkItem = std::move(opt.beforeWorkItem);
  reloadConfig = std::move(opt.reloadConfig);
  ctx.runId = randomRunId();
  const DaemonConfig& cfg = ctx.config;
  ctx.calibrations = loadDaemonCalibrations(cfg);
  ctx.setCalibrationId(ctx.calibrations.combinedId);
  offered = ctx.calibrations.ids;
  MetricsConfig mc = cfg.metrics;
  mc.version = ctx.version;
  mc.calibrationId = ctx.calibrations.combinedId;
  for (const auto& pc : cfg.spacecraft) mc.spacecraft.push_back(pc.spacecraft);
  ctx.log = std::make_unique<Logger>(cfg.logLevel, cfg.logJson);
  // FFTW wisdom before any deconvolver is planned (the workers plan; docs/performance.md).
  const auto wisdom = calibration::importWisdomFile(cfg.fftWisdomFile);
  ctx.log->log(wisdom.warning() ? LogLevel::kWarning : LogLevel::kInfo, "fftw_wisdom",
               {{"detail", wisdom.message}});
  ctx.metrics = std::make_unique<Metrics>(mc);
  ctx.monitorMetrics =
      std::make_unique<MonitorMetrics>(*ctx.metrics, cfg.spacecraftIds(), cfg.monitors.stage);
  for (const auto& [sc, ids] : ctx.calibrations.ids) {
    ctx.metrics->calibrationInfo(sc, "nbr", ids.first);
    ctx.metrics->calibrationInfo(sc, "hbr", ids.second);
  }
  PublisherConfig pubConfig = cfg.publisher;
  ctx.mode->tunePublisher(pubConfig);
  ctx.publisher = std::make_unique<Publisher>(pubConfig, ctx.metrics.get());
}

// Live with journal.directory: continue the previous run when its journal allows, else a new run
// saying why (docs/journal.md).
void Daemon::Impl::openJournal() {
  const DaemonConfig& cfg = ctx.config;
  if (!ctx.mode->journals() || !cfg.journal.enabled()) return;
  ctx.journal = std::make_unique<InputJournal>(cfg.journal);
  const JournalRecovery& rec = ctx.journal->recovery();
  const std::string shaping = pipelineId(cfg);
  const std::string& calibrationId = ctx.calibrations.combinedId;
  JournalStart& js = ctx.journalStart;
  Logger& log = *ctx.log;
  if (rec.recover && rec.calibrationId != calibrationId) {
    js.newRunReason = "run " + rec.runId + " used calibration " + rec.calibrationId +
                      ", this configuration " + calibrationId +
                      ": a re-run would not reproduce what was published";
    log.log(LogLevel::kWarning, "journal_new_run",
            {{"run_id", ctx.runId}, {"previous_run", rec.runId}, {"reason", js.newRunReason}});
  } else if (rec.recover && rec.pipelineId != shaping) {
    js.newRunReason = "run " + rec.runId +
                      " used other message settings (apid_map, tracker, spacecraft, " +
                      "output cadences: " + rec.pipelineId + ", now " + shaping +
                      "): a re-run would not " + "reproduce the messages published";
    log.log(LogLevel::kWarning, "journal_new_run",
            {{"run_id", ctx.runId}, {"previous_run", rec.runId}, {"reason", js.newRunReason}});
  } else if (rec.recover) {
    // The same run continues: same run_id, sequences and sample indices go on (docs/journal.md).
    ctx.runId = rec.runId;
    js.recovering = true;
    for (const auto& [topic, next] : rec.sequences) ctx.sequencer.restore(topic, next);
    js.reprimeUntil = rec.positions;
    Logger::Fields f{
        {"run_id", ctx.runId},
        {"segments", rec.segments.size()},
        {"packets", rec.end.packets},
        {"checkpointed_packets", rec.checkpointed.packets},
        {"detail",
         "continuing run after an unclean stop: the journal holds what the checkpoint needs; "
         "re-priming from it"}};
    if (rec.truncatedTailBytes > 0) f.emplace_back("torn_tail_octets_cut", rec.truncatedTailBytes);
    log.log(LogLevel::kWarning, "journal_continue", f);
  } else {
    // A damaged or missing journal is a warning (what was published may now be published again,
    // under the new run id); a clean stop or a first start is not.
    js.newRunReason =
        rec.reason.empty() ? "no journal yet in " + cfg.journal.directory : rec.reason;
    const bool benign = rec.reason.empty() || rec.reason.ends_with("ended cleanly");
    log.log(benign ? LogLevel::kInfo : LogLevel::kWarning, "journal_new_run",
            {{"run_id", ctx.runId}, {"previous_run", rec.runId}, {"reason", js.newRunReason}});
  }
  ctx.journal->start(ctx.runId, calibrationId, shaping);
  ctx.publisher->setSentObserver(ctx.journal.get());
}

// The workers (each with its channel), the ingest stage feeding them, the status reporter reading
// them all; a stop wakes the status thread.
void Daemon::Impl::buildParts() {
  const DaemonConfig& cfg = ctx.config;
  QueueBounds bounds;
  bounds.workItems = static_cast<std::size_t>(cfg.queuePacketsPerSpacecraft);
  ctx.mode->boundQueues(bounds);
  std::map<int, SpacecraftChannel*> channels;
  for (const auto& pc : cfg.spacecraft) {
    workers.push_back(std::make_unique<SpacecraftWorker>(ctx, pc, bounds.workItems));
    channels[pc.spacecraft] = &workers.back()->channel();
  }
  ingest = std::make_unique<IngestStage>(ctx, channels);
  reporter = std::make_unique<StatusReporter>(ctx, *ingest, channels);
  ctx.addStopHook([r = reporter.get()] { r->wake(); });
}

// The control socket, bound now (a port in use fails the start): requests go to the replay's
// controller; live (no controller) it answers status only. A stop releases a paused replay.
void Daemon::Impl::openControl() {
  ReplayController* replay = ctx.mode->replayControl();
  if (replay) ctx.addStopHook([replay] { replay->shutdown(); });
  if (!ctx.config.control.enabled()) return;
  Metrics* metrics = ctx.metrics.get();
  control = std::make_unique<ControlServer>(
      ctx.config.control,
      [this, replay](const v1::ControlRequest& req) {
        return answerControl(req, replay, ctx.runId);
      },
      [metrics] { metrics->connectionRefused("control"); });
}

Daemon::Daemon(DaemonOptions options) : impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.openServices(options);
  d.openJournal();
  d.buildParts();
  d.ctx.mode->openSources(d.ctx.config, *d.ctx.metrics, *d.ctx.log);
  d.openControl();
}

Daemon::~Daemon() {
  stop();
  impl_->joinAll();
}

void Daemon::Impl::joinAll() {
  for (auto& t : inputThreads)
    if (t.joinable()) t.join();
  if (decodeThread.joinable()) decodeThread.join();
  for (auto& t : workerThreads)
    if (t.joinable()) t.join();
  if (statusThread.joinable()) statusThread.join();
}

void Daemon::Impl::startThreads(std::latch& prepared) {
  decodeThread = std::thread([this] {
    ctx.guarded("decode", 0, [this] { ingest->decodeLoop(); });
    ingest->abandon();  // after a failure; nothing left to do after a clean end
  });
  for (auto& w : workers)
    workerThreads.emplace_back([w = w.get(), &prepared] { w->threadMain(prepared); });
  statusThread =
      std::thread([this] { ctx.guarded("status", 0, [this] { reporter->threadMain(); }); });
}

void Daemon::Impl::startInputs() {
  for (const auto& src : ctx.mode->sources())
    inputThreads.emplace_back(
        [this, p = src.get()] { ctx.guarded("input", 0, [this, p] { ingest->inputLoop(*p); }); });
}

// Without a journal to re-run first, the inputs start at once: what arrives while the pipelines
// are prepared (FFTW planning: seconds, more on a loaded machine) waits in the daemon's own
// bounded queues (the decode thread waits for room until then) instead of in ZeroMQ's per-sender
// pipes, which hold only receive_high_water_mark messages (issue 19).
// With a journal (a deployment that restarts after a crash), nothing is published for
// journal.resume_wait_s after the output is bound: the subscribers of the previous run reconnect
// (ZeroMQ retries every 100 ms) before the re-run publishes what the crash withheld, or a
// sender's backlog comes in.
int Daemon::run() {
  Impl& d = *impl_;
  DaemonContext& ctx = d.ctx;
  std::latch prepared(static_cast<std::ptrdiff_t>(d.workers.size()));
  if (d.control) d.control->start();  // replay control: answers from now on
  d.startThreads(prepared);
  const bool recovering = ctx.journalStart.recovering;
  const bool resumeWait = ctx.journal && ctx.config.journal.resumeWaitS > 0.0;
  if (!recovering && !resumeWait) d.startInputs();
  const auto bound = SteadyClock::now();
  prepared.wait();
  d.saveWisdom();  // live: every deconvolver is planned now
  ctx.pipelinesReady.store(true);
  if (resumeWait) {
    const auto until = bound + std::chrono::duration_cast<SteadyClock::duration>(
                                   std::chrono::duration<double>(ctx.config.journal.resumeWaitS));
    while (!ctx.stopping() && SteadyClock::now() < until)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (recovering) d.ingest->rerunJournal();
  if (recovering || resumeWait) d.startInputs();
  ctx.metrics->setReady(true);
  d.reporter->notifyReady();
  std::string inputs;
  for (const auto& e : ctx.mode->inputEndpoints()) inputs += (inputs.empty() ? "" : ",") + e;
  ctx.log->log(LogLevel::kInfo, "start",
               {{"run_id", ctx.runId},
                {"mode", std::string(ctx.mode->name())},
                {"version", ctx.version},
                {"calibration_id", ctx.calibrationId()},
                {"inputs", inputs},
                {"output", ctx.publisher->endpoint()},
                {"metrics_port", ctx.metrics->boundPort()}});
  d.waitForInput();
  return d.finish();
}

// The end of the input (every source ended or was stopped), then every item decoded, calibrated
// and published (segments flushed) in that order.
void Daemon::Impl::waitForInput() {
  for (auto& t : inputThreads) t.join();
  inputThreads.clear();
  reporter->notifyStopping();  // the end of a replay's input (a stop() has sent it already)
  ingest->closeInput();
  decodeThread.join();
  for (auto& t : workerThreads) t.join();
  workerThreads.clear();
  saveWisdom();  // replay plans at the first packet of each rate
  reporter->setInputDone();
  statusThread.join();
}

// A last status (input_done), the publisher closed (it flushes its queue within its linger), the
// journal closed clean, the mode's verdict on its input, the stop line; the exit status.
int Daemon::Impl::finish() {
  const v1::Status last = reporter->publishStatus(false);
  ctx.metrics->setReady(false);
  ctx.publisher->close();
  ctx.checkPublisher();
  if (ctx.journal) {
    ctx.checkJournal();
    ctx.journal->closeClean();
  }
  std::uint64_t validPackets = 0;
  for (const auto a : ingest->frontEndCounters().accepted) validPackets += a;
  if (auto problem = ctx.mode->inputProblem(validPackets, *ctx.log)) ctx.fail(*problem);
  Logger::Fields f{{"run_id", ctx.runId},
                   {"uptime_s", last.uptime_s()},
                   {"messages_offered", last.messages_offered()},
                   {"packets_rejected", last.packets_rejected()}};
  ctx.mode->addStopFields(f);
  for (const auto& x : last.spacecraft()) {
    const std::string p = "sc" + std::to_string(x.spacecraft()) + "_";
    f.emplace_back(p + "samples_decoded", x.samples_decoded());
    f.emplace_back(p + "samples_published", x.samples_published());
    f.emplace_back(p + "missing_samples", x.missing_samples());
  }
  ctx.log->log(LogLevel::kInfo, "stop", f);
  return ctx.failed() ? 1 : 0;
}

bool Daemon::reload() {
  Impl& d = *impl_;
  DaemonContext& ctx = d.ctx;
  std::lock_guard lock(d.reloadMu);
  DaemonConfig next;
  DaemonCalibrations cals;
  try {
    next = d.reloadConfig ? d.reloadConfig() : loadDaemonConfig(ctx.config.path);
    cals = loadDaemonCalibrations(next);  // every table read and kernel designed, as at start
  } catch (const std::exception& e) {
    ctx.metrics->configReload(false);
    ctx.log->log(LogLevel::kError, "reload_failed",
                 {{"error", e.what()},
                  {"detail",
                   "SIGHUP: the configuration is not valid; staffd keeps running on the "
                   "configuration it has"}});
    return false;
  }
  ctx.metrics->configReload(true);
  std::string notLive;
  for (const auto& s : settingsNotLive(ctx.config, next))
    notLive += (notLive.empty() ? "" : ", ") + s;
  if (!notLive.empty())
    ctx.log->log(LogLevel::kWarning, "reload_not_live",
                 {{"settings", notLive},
                  {"detail",
                   "these settings cannot change while staffd runs: left as they were "
                   "(restart staffd to apply them)"}});
  d.offerCalibrations(cals);
  return true;
}

// A valid reload's calibrations to the workers whose ids change (from their next segment start).
void Daemon::Impl::offerCalibrations(const DaemonCalibrations& cals) {
  std::string changed;
  for (auto& w : workers) {
    const int sc = w->spacecraft();
    const auto ids = cals.ids.find(sc);
    if (ids == cals.ids.end() || ids->second == offered.at(sc)) continue;  // gone, or the same
    changed += (changed.empty() ? "sc" : ", sc") + std::to_string(sc) + " nbr " +
               offered.at(sc).first + " -> " + ids->second.first + " hbr " + offered.at(sc).second +
               " -> " + ids->second.second;
    if (ctx.journal) continue;
    w->offerCalibrations(cals.bySpacecraft.at(sc), ids->second);
    offered[sc] = ids->second;
  }
  if (changed.empty()) {
    ctx.log->log(LogLevel::kInfo, "reload",
                 {{"detail", "SIGHUP: valid; the calibration is unchanged"}});
    return;
  }
  if (ctx.journal) {
    ctx.log->log(LogLevel::kWarning, "reload_not_live",
                 {{"settings", "transfer_functions, calibration"},
                  {"changed", changed},
                  {"detail",
                   "with journal.directory a restart re-runs the journal and must "
                   "reproduce what was published: restart staffd to apply the new "
                   "calibration (the next run is a new run)"}});
    return;
  }
  ctx.setCalibrationId(cals.combinedId);
  ctx.metrics->setCalibrationId(cals.combinedId);
  ctx.log->log(LogLevel::kInfo, "reload",
               {{"changed", changed},
                {"calibration_id", cals.combinedId},
                {"detail",
                 "SIGHUP: the new calibration applies from each spacecraft's next "
                 "segment start (CALIBRATION_CHANGE event)"}});
}

const std::string& Daemon::failure() const {
  return impl_->ctx.failure();
}

void Daemon::stop() {
  Impl& d = *impl_;
  d.reporter->notifyStopping();
  d.ctx.requestStop();
}

std::string Daemon::outputEndpoint() const {
  return impl_->ctx.publisher->endpoint();
}
std::string Daemon::controlEndpoint() const {
  return impl_->control ? impl_->control->endpoint() : std::string();
}
std::vector<std::string> Daemon::inputEndpoints() const {
  return impl_->ctx.mode->inputEndpoints();
}
std::uint16_t Daemon::metricsPort() const {
  return impl_->ctx.metrics->boundPort();
}
const std::string& Daemon::runId() const {
  return impl_->ctx.runId;
}
std::string Daemon::calibrationId() const {
  return impl_->ctx.calibrationId();
}

}  // namespace staff::transport
