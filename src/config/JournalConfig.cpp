// JournalConfig: checks, the directory check, the mapping from staffd.journal.
#include "config/JournalConfig.hpp"

#include <limits.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "core/Error.hpp"
#include "staff/v1/config.pb.h"

namespace staff::transport {
namespace {

namespace fs = std::filesystem;

std::string errnoText(int error) {
  return error == 0 ? "unknown error" : std::strerror(error);
}

}  // namespace

void JournalConfig::validate() const {
  if (!enabled()) return;
  if (segmentBytes < 4096 || segmentBytes > (1ull << 40))
    throw core::ConfigError("journal.segment_bytes", "must be 4096 .. 2^40",
                            "use 67108864 (64 MiB, the default)");
  if (retainSegments < 1 || retainSegments > 1'000'000)
    throw core::ConfigError("journal.retain_segments", "must be 1 .. 1000000",
                            "use 64 (the default)");
  if (!(resumeWaitS >= 0.0 && resumeWaitS <= 60.0))
    throw core::ConfigError("journal.resume_wait_s", "must be in [0, 60]",
                            "leave it unset for 1 (s): longer than ZeroMQ's reconnect interval");
  if (!(fsyncIntervalS > 0.0 && fsyncIntervalS <= 3600.0))
    throw core::ConfigError("journal.fsync_interval_s", "must be in (0, 3600]",
                            "use 1 (the default)");
}

void JournalConfig::checkDirectory() const {
  if (!enabled()) return;
  const std::string field = "journal.directory";
  const std::string fix =
      "give a directory staffd can create and write (the systemd unit's is /var/lib/staff/journal)";
  const fs::path dir(directory);
  // Name limits first: beyond them every file operation fails with ENAMETOOLONG.
  for (const auto& part : dir) {
    const std::string name = part.string();
    if (name.size() > NAME_MAX)
      throw core::ConfigError(field,
                              "'" + name.substr(0, 40) + "...' is " + std::to_string(name.size()) +
                                  " characters long, more than a file name may be (" +
                                  std::to_string(NAME_MAX) + ")",
                              "use a shorter directory name");
  }
  if (directory.size() + 1 + kJournalLongestFileName >= PATH_MAX)
    throw core::ConfigError(field,
                            "is " + std::to_string(directory.size()) +
                                " characters long: the journal's file paths would exceed " +
                                std::to_string(PATH_MAX) + " (PATH_MAX)",
                            "use a shorter path");
  // The nearest part that exists must be a directory this process may write into.
  fs::path existing = dir;
  std::error_code ec;
  while (!existing.empty() && !fs::exists(existing, ec)) existing = existing.parent_path();
  if (existing.empty()) existing = ".";
  if (!fs::is_directory(existing, ec))
    throw core::ConfigError(field, "'" + existing.string() + "' exists and is not a directory",
                            fix);
  if (::access(existing.c_str(), W_OK | X_OK) != 0) {
    const int error = errno;
    const std::string what = existing == dir ? "'" + directory + "'"
                                             : "'" + existing.string() + "' (where '" + directory +
                                                   "' would be created)";
    throw core::ConfigError(field, what + " is not writable: " + errnoText(error),
                            error == EROFS
                                ? "mount it read-write or " + fix
                                : "chown or chmod it for the user staffd runs as, or " + fix);
  }
}

JournalConfig JournalConfig::fromProto(const v1::JournalConfig& p) {
  JournalConfig c;
  c.directory = p.directory();
  if (p.has_segment_bytes()) c.segmentBytes = p.segment_bytes();
  if (p.has_retain_segments()) c.retainSegments = p.retain_segments();
  switch (p.fsync()) {
    case v1::JournalConfig::ROTATE:
      c.fsync = JournalFsync::kRotate;
      break;
    case v1::JournalConfig::NEVER:
      c.fsync = JournalFsync::kNever;
      break;
    default:
      c.fsync = JournalFsync::kInterval;
      break;
  }
  if (p.has_fsync_interval_s()) c.fsyncIntervalS = p.fsync_interval_s();
  if (p.has_resume_wait_s()) c.resumeWaitS = p.resume_wait_s();
  c.validate();
  c.checkDirectory();
  return c;
}

}  // namespace staff::transport
