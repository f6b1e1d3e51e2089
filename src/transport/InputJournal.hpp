// staffd's input journal (docs/journal.md): every accepted raw packet appended to rotating ICD raw
// packet files, plus a checkpoint of what was published, so that a restart after SIGKILL re-primes
// the pipelines from the journal and continues the run without repeating published output.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "transport/Publisher.hpp"

namespace staff::v1 {
class JournalConfig;
}
namespace staff::telemetry {
class RawFileWriter;
}

namespace staff::transport {

enum class JournalFsync : std::uint8_t {
  kInterval,  // fflush per packet; fsync every fsyncIntervalS and at rotation (default)
  kRotate,    // fflush per packet; fsync at rotation and at a clean stop
  kNever,     // fflush per packet only (survives SIGKILL, not a power loss)
};

struct JournalConfig {
  std::string directory;                        // empty: no journal
  std::uint64_t segmentBytes = 64ull << 20;     // a segment file is closed past this size
  int retainSegments = 64;                      // segment files kept in the directory (all runs)
  JournalFsync fsync = JournalFsync::kInterval;
  double fsyncIntervalS = 1.0;

  bool enabled() const { return !directory.empty(); }
  void validate() const;  // throws core::ConfigError naming journal.<field>
  static JournalConfig fromProto(const v1::JournalConfig& proto);
};

// What the directory says about the last run, read at construction.
struct JournalRecovery {
  bool recover = false;                     // the last run ended unclean and can be continued
  std::string runId;                        // that run
  std::string reason;                       // why a journal that exists is not continued
  std::string calibrationId;                // the run's (a re-run with other tables would differ)
  std::vector<std::string> segments;        // its segment files, in order
  std::vector<std::uint64_t> flushAfter;    // front-end hold-timeout flushes: after this many packets
  std::map<int, std::uint64_t> positions;   // spacecraft -> deterministic messages published
  std::map<std::string, std::uint64_t> sequences;  // topic -> next header.sequence
};

// Stores the open segment writer, its number and size, the checkpoint state (positions, next
// sequences, clean/pruned flags) and the fsync clock. append()/markFlush() on the decode thread;
// sent()/batchDone() on the publisher's sender thread; checkpoint state under one mutex. The
// checkpoint file is replaced atomically (write a temporary file, rename) after every batch the
// publisher sends, so it never says more was published than was handed to ZeroMQ.
class InputJournal final : public SentObserver {
 public:
  explicit InputJournal(const JournalConfig& config);  // creates the directory, reads the checkpoint
  ~InputJournal() override;
  InputJournal(const InputJournal&) = delete;
  InputJournal& operator=(const InputJournal&) = delete;

  const JournalRecovery& recovery() const { return recovery_; }
  // Starts writing for `runId`: continues a recovered run (positions, sequences, next segment
  // number) or starts a new one; writes the checkpoint (clean 0). Throws when it cannot write.
  void start(const std::string& runId, const std::string& calibrationId);
  // Appends one accepted packet (false on a write error, counted).
  bool append(std::span<const std::uint8_t> packet);
  // The front end released held packets on its hold timeout after `packets` journaled packets.
  void markFlush(std::uint64_t packets);
  // Everything was published and the publisher closed: the run ends clean (no re-prime next time).
  void closeClean();

  void sent(const std::string& topic, const PublishTag& tag) override;
  void batchDone() override;

  std::uint64_t writeErrors() const { return writeErrors_; }
  static std::string segmentName(const std::string& runId, int number);

 private:
  void openSegment();
  void prune();
  void writeCheckpoint();  // caller holds mutex_

  JournalConfig config_;
  JournalRecovery recovery_;
  std::string runId_;
  std::string calibrationId_;                         // written to the checkpoint
  std::unique_ptr<telemetry::RawFileWriter> writer_;  // the open segment
  int segmentNumber_ = 0;                             // of the open segment (1, 2, ...)
  std::uint64_t lastSync_ = 0;                        // steady-clock ms of the last fsync
  std::atomic<std::uint64_t> writeErrors_{0};
  std::mutex mutex_;                                  // guards the checkpoint state below
  std::map<int, std::uint64_t> positions_;
  std::map<std::string, std::uint64_t> sequences_;
  bool pruned_ = false;                               // a segment of this run was removed
  bool clean_ = false;
  bool dirty_ = false;                                // state changed since the last write
};

}  // namespace staff::transport
