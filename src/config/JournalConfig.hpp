// The input journal's settings (staffd.journal): directory, rotation, fsync policy (the journal
// itself: journal/InputJournal.hpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace staff::v1 {
class JournalConfig;
}

namespace staff::transport {

enum class JournalFsync : std::uint8_t {
  kInterval,  // fflush per packet; fsync every fsyncIntervalS and at rotation (default)
  kRotate,    // fflush per packet; fsync at rotation and at a clean stop
  kNever,     // fflush per packet only (survives SIGKILL, not a power loss)
};

// The longest name the journal writes in its directory: "journal-<16 hex>-<6 digits>.dwp".
inline constexpr std::size_t kJournalLongestFileName = 31;

struct JournalConfig {
  std::string directory;                     // empty: no journal
  std::uint64_t segmentBytes = 64ull << 20;  // a segment file is closed past this size
  int retainSegments = 64;                   // segment files kept in the directory (all runs)
  JournalFsync fsync = JournalFsync::kInterval;
  double fsyncIntervalS = 1.0;
  double resumeWaitS = 1.0;  // wait after binding the output at a start (subscribers reconnect)

  bool enabled() const { return !directory.empty(); }
  void validate() const;  // throws core::ConfigError naming journal.<field>
  // Whether the directory can be created and written, without creating anything: every component
  // fits the file system's name limit, the nearest existing ancestor is a directory that this
  // process may write (access(2): a read-only mount fails it even for root). Throws
  // core::ConfigError naming journal.directory with the errno and the fix.
  void checkDirectory() const;
  static JournalConfig fromProto(const v1::JournalConfig& proto);
};

}  // namespace staff::transport
