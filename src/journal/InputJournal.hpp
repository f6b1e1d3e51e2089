// staffd's input journal (docs/journal.md): every accepted raw packet appended to rotating ICD raw
// packet files, plus a checkpoint of what was published and of how much journal it derives from,
// so that a restart after SIGKILL re-primes the pipelines from the journal and continues the run
// without repeating published output, and starts a new run whenever the journal cannot reproduce
// the checkpoint exactly (a segment missing, cut short or damaged, a write that failed).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "config/JournalConfig.hpp"
#include "net/Publisher.hpp"

namespace staff::telemetry {
class RawFileWriter;
}

namespace staff::transport {

// Where the journal stood when a checkpoint was written: everything the published output derives
// from (packets are journalled before their samples reach the pipelines).
struct JournalPosition {
  int segment = 0;                 // the open segment (1, 2, ...); 0: nothing journalled yet
  std::uint64_t segmentBytes = 0;  // octets of it written
  std::uint64_t packets = 0;       // packets journalled in all, across segments 1..segment
  std::uint64_t flushes = 0;       // flush marks written (hold timeout and idle)
  std::uint64_t hash = 0xcbf29ce484222325ULL;  // FNV-1a 64 (from its offset basis) of every octet
                                               // of segments 1..segment-1 and the first
                                               // segmentBytes of `segment`, in order
  bool operator==(const JournalPosition&) const = default;
};

// What the directory says about the last run, read and verified at construction.
struct JournalRecovery {
  bool recover = false;               // the last run ended unclean and its journal is intact
  std::string runId;                  // that run
  std::string reason;                 // why a journal that exists is not continued
  std::string calibrationId;          // the run's (a re-run with other tables would differ)
  std::string pipelineId;             // the run's message-shaping settings (Daemon: pipelineId)
  std::vector<std::string> segments;  // its segment files, in order: every packet re-runs
  std::vector<std::uint64_t>
      flushAfter;  // front-end flushes (hold timeout, idle): after this many packets
  std::vector<int> flushSpacecraft;  // per flushAfter: 0 a hold-timeout flush, else the spacecraft
                                     // whose segment an idle flush (tracker.idle_flush_s) ended
  std::map<int, std::uint64_t> positions;          // spacecraft -> deterministic messages published
  std::map<std::string, std::uint64_t> sequences;  // topic -> next header.sequence
  JournalPosition checkpointed;                    // what the checkpoint needs (verified present)
  JournalPosition end;                   // the end of the journal (>= checkpointed), continued
  std::uint64_t truncatedTailBytes = 0;  // a torn write after the checkpointed part, cut off
};

// Stores the open segment writer, the journal position (segment, octets, packets, running hash),
// the checkpoint state (positions, next sequences, clean/pruned/failed flags), the fsync clock and
// a checkpoint writer thread. append()/markFlush() on the decode thread; sent()/batchDone() on the
// publisher's sender thread; position and checkpoint state under one mutex, the checkpoint file
// under another. After every batch the publisher sends, the state is taken and the writer thread
// replaces the checkpoint atomically (write a temporary file, fsync unless fsync NEVER, rename;
// the newest pending state only), so it never says more was published, or journalled, than was. A
// failed write (a packet, a flush mark, a rotation, the checkpoint) is sticky: nothing more is
// journalled, no segment is created, the checkpoint is marked write_failed (or removed when even
// that cannot be written), and failed() says why; the run then cannot be continued after a crash,
// which is the point.
class InputJournal final : public SentObserver {
 public:
  // Reads and verifies the checkpoint and the segments it needs; truncates a torn write after the
  // checkpointed part of the last segment. Does not create anything. Throws core::ConfigError
  // naming journal.directory when it is not a usable directory.
  explicit InputJournal(const JournalConfig& config);
  ~InputJournal() override;
  InputJournal(const InputJournal&) = delete;
  InputJournal& operator=(const InputJournal&) = delete;

  const JournalRecovery& recovery() const { return recovery_; }
  // Starts writing for `runId`: continues a recovered run (positions, sequences, journal position)
  // or starts a new one; creates the directory and writes the checkpoint (clean 0). Throws
  // std::runtime_error naming journal.directory and the errno when it cannot write.
  void start(const std::string& runId, const std::string& calibrationId,
             const std::string& pipelineId);
  // Appends one accepted packet; false when it was not journalled (the sticky failure).
  bool append(std::span<const std::uint8_t> packet);
  // The front end released held packets on its hold timeout after `packets` journaled packets
  // (idleSpacecraft 0), or ended spacecraft idleSpacecraft's segment on its idle flush.
  void markFlush(std::uint64_t packets, int idleSpacecraft = 0);
  // Everything was published and the publisher closed: the run ends clean (no re-prime next time).
  void closeClean();
  // The run must not be continued after this process (a re-run that came up short): the same as a
  // write failure, with `why` as the failure.
  void abandon(const std::string& why) { fail(why, 0); }

  void sent(const std::string& topic, const PublishTag& tag) override;
  void batchDone() override;

  // True once a write failed (sticky); failure() says what and why (with the errno).
  bool failed() const { return failed_.load(); }
  std::string failure() const;
  // Accepted packets that could not be journalled (after the failure).
  std::uint64_t packetsNotWritten() const { return notWritten_.load(); }
  JournalPosition position() const;
  static std::string segmentName(const std::string& runId, int number);

 private:
  struct Snapshot {
    std::string text;            // the checkpoint file's content
    std::uint64_t sequence = 0;  // order of the snapshots taken
    bool failed = false;         // taken after the failure (it says write_failed 1)
  };
  bool openSegment();  // false (and the failure) when the next segment cannot be made
  void prune();
  Snapshot snapshotLocked();  // caller holds mutex_
  bool writeCheckpoint();     // caller holds mutex_; snapshot and write now; false when it failed
  bool writeFile(const Snapshot& snapshot);  // takes fileMutex_
  void writerLoop();
  void stopWriter();  // writes what is pending, then joins the writer thread
  void fail(const std::string& what,
            int error);  // the sticky failure (error: errno, 0 none); takes mutex_
  void failLocked(const std::string& what, int error);

  JournalConfig config_;
  JournalRecovery recovery_;
  std::string runId_;
  std::string calibrationId_;                         // written to the checkpoint
  std::string pipelineId_;                            // written to the checkpoint
  std::unique_ptr<telemetry::RawFileWriter> writer_;  // the open segment
  std::uint64_t lastSync_ = 0;                        // steady-clock ms of the last fsync
  std::atomic<bool> failed_{false};
  std::atomic<std::uint64_t> notWritten_{0};
  mutable std::mutex mutex_;  // guards everything below
  JournalPosition position_;  // what is written and flushed
  std::map<int, std::uint64_t> positions_;
  std::map<std::string, std::uint64_t> sequences_;
  std::string failure_;  // the first failure, in words
  bool pruned_ = false;  // a segment of this run was removed
  bool clean_ = false;
  bool dirty_ = false;               // published state changed since the last snapshot
  std::optional<Snapshot> pending_;  // taken at batchDone, for the writer thread
  std::uint64_t snapshots_ = 0;      // snapshots taken
  bool stopWriter_ = false;
  std::condition_variable writerCv_;
  std::mutex fileMutex_;       // guards the checkpoint files and written_
  std::uint64_t written_ = 0;  // sequence of the snapshot on disk
  std::thread writerThread_;   // writes pending_ (declared last: joined first)
};

}  // namespace staff::transport
