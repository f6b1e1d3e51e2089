// What staffd's parts share: stop, failure, once-only health reports (DaemonContext.hpp).
#include "daemon/DaemonContext.hpp"

#include <cstdlib>
#include <exception>

namespace staff::transport {

DaemonContext::~DaemonContext() {
  mode.reset();
}

void DaemonContext::requestStop() {
  stopping_.store(true);
  if (mode) mode->stopSources();
  for (const auto& hook : stopHooks_) hook();
}

void DaemonContext::fail(const std::string& why) {
  {
    std::lock_guard lock(failureMu_);
    if (failure_.empty()) failure_ = why;
  }
  requestStop();
}

bool DaemonContext::failed() const {
  std::lock_guard lock(failureMu_);
  return !failure_.empty();
}

void DaemonContext::guarded(const char* thread, int sc,
                            const std::function<void()>& body) noexcept {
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
    const std::string name =
        sc > 0 ? std::string(thread) + " sc" + std::to_string(sc) : std::string(thread);
    log->log(LogLevel::kError, "thread_failed",
             {{"thread", thread},
              {"sc", sc},
              {"error", what},
              {"detail", "the daemon stops (exit 1) after publishing what it holds"}});
    fail(name + " failed: " + what);
  } catch (...) {
    std::abort();  // not even the report could be made (out of memory)
  }
}

std::string DaemonContext::calibrationId() const {
  std::lock_guard lock(calibrationIdMu_);
  return calibrationId_;
}

void DaemonContext::setCalibrationId(std::string id) {
  std::lock_guard lock(calibrationIdMu_);
  calibrationId_ = std::move(id);
}

void DaemonContext::checkPublisher() {
  const std::string why = publisher->failure();
  if (why.empty() || publisherFailureReported_.exchange(true)) return;
  metrics->setUnhealthy("publisher failed: " + why);
  log->log(LogLevel::kError, "publisher_failed",
           {{"run_id", runId},
            {"error", why},
            {"detail", "nothing more is published; /healthz reports unhealthy: restart staffd"}});
}

void DaemonContext::checkJournal() {
  if (!journal || !journal->failed() || journalFailureReported_.exchange(true)) return;
  const std::string why = journal->failure();
  metrics->journalWriteFailed(why);
  log->log(LogLevel::kError, "journal_write_failed",
           {{"run_id", runId},
            {"error", why},
            {"detail",
             "nothing more is journalled: after a crash or kill the next start is a new run; "
             "/healthz reports unhealthy"}});
}

}  // namespace staff::transport
