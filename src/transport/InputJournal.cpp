// Input journal: rotating raw packet files and the publish checkpoint (docs/journal.md).
#include "transport/InputJournal.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "core/Error.hpp"
#include "staff/v1/config.pb.h"
#include "telemetry/RawFileReader.hpp"

namespace staff::transport {
namespace {

namespace fs = std::filesystem;

constexpr const char* kCheckpoint = "checkpoint";

std::uint64_t steadyMs() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now().time_since_epoch()).count());
}

// "journal-<run>-<number>.dwp" -> (run, number); false for other names.
bool parseSegmentName(const std::string& name, std::string& run, int& number) {
  if (!name.starts_with("journal-") || !name.ends_with(".dwp")) return false;
  const std::string mid = name.substr(8, name.size() - 12);
  const auto dash = mid.rfind('-');
  if (dash == std::string::npos || dash == 0) return false;
  run = mid.substr(0, dash);
  try {
    number = std::stoi(mid.substr(dash + 1));
  } catch (...) {
    return false;
  }
  return number > 0;
}

std::string flushesName(const std::string& run) { return "journal-" + run + ".flushes"; }

}  // namespace

void JournalConfig::validate() const {
  if (!enabled()) return;
  if (segmentBytes < 4096 || segmentBytes > (1ull << 40))
    throw core::ConfigError("journal.segment_bytes", "must be 4096 .. 2^40", "use 67108864 (64 MiB, the default)");
  if (retainSegments < 1 || retainSegments > 1'000'000)
    throw core::ConfigError("journal.retain_segments", "must be 1 .. 1000000", "use 64 (the default)");
  if (!(fsyncIntervalS > 0.0 && fsyncIntervalS <= 3600.0))
    throw core::ConfigError("journal.fsync_interval_s", "must be in (0, 3600]", "use 1 (the default)");
}

JournalConfig JournalConfig::fromProto(const v1::JournalConfig& p) {
  JournalConfig c;
  c.directory = p.directory();
  if (p.has_segment_bytes()) c.segmentBytes = p.segment_bytes();
  if (p.has_retain_segments()) c.retainSegments = p.retain_segments();
  switch (p.fsync()) {
    case v1::JournalConfig::ROTATE: c.fsync = JournalFsync::kRotate; break;
    case v1::JournalConfig::NEVER: c.fsync = JournalFsync::kNever; break;
    default: c.fsync = JournalFsync::kInterval; break;
  }
  if (p.has_fsync_interval_s()) c.fsyncIntervalS = p.fsync_interval_s();
  c.validate();
  return c;
}

std::string InputJournal::segmentName(const std::string& runId, int number) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%06d", number);
  return "journal-" + runId + "-" + buf + ".dwp";
}

InputJournal::InputJournal(const JournalConfig& config) : config_(config) {
  config_.validate();
  std::error_code ec;
  fs::create_directories(config_.directory, ec);
  if (!fs::is_directory(config_.directory))
    throw std::runtime_error("journal.directory '" + config_.directory + "' cannot be created: " + ec.message());
  const fs::path dir(config_.directory);
  std::ifstream in(dir / kCheckpoint);
  if (!in) return;  // no journal yet
  std::string line, run;
  bool clean = true, pruned = false;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::string key;
    ss >> key;
    if (key == "run") ss >> run;
    else if (key == "clean") ss >> clean;
    else if (key == "calibration") ss >> recovery_.calibrationId;
    else if (key == "pruned") ss >> pruned;
    else if (key == "position") {
      int sc = 0;
      std::uint64_t n = 0;
      if (ss >> sc >> n) recovery_.positions[sc] = n;
    } else if (key == "sequence") {
      std::string topic;
      std::uint64_t n = 0;
      if (ss >> topic >> n) recovery_.sequences[topic] = n;
    }
  }
  if (run.empty()) {
    recovery_.reason = "the checkpoint names no run";
    return;
  }
  recovery_.runId = run;
  if (clean) {
    recovery_.reason = "run " + run + " ended cleanly";
    return;
  }
  if (pruned) {
    recovery_.reason = "run " + run + " lost its first journal segments to retention (journal.retain_segments)";
    return;
  }
  std::vector<std::pair<int, std::string>> segs;
  for (const auto& e : fs::directory_iterator(dir)) {
    std::string r;
    int n = 0;
    if (e.is_regular_file() && parseSegmentName(e.path().filename().string(), r, n) && r == run)
      segs.emplace_back(n, e.path().string());
  }
  std::sort(segs.begin(), segs.end());
  for (std::size_t i = 0; i < segs.size(); ++i) {
    if (segs[i].first != static_cast<int>(i) + 1) {
      recovery_.reason = "run " + run + ": journal segment " + std::to_string(i + 1) + " is missing";
      return;
    }
    recovery_.segments.push_back(segs[i].second);
  }
  std::ifstream fl(dir / flushesName(run));
  for (std::uint64_t n = 0; fl >> n;) recovery_.flushAfter.push_back(n);
  recovery_.recover = true;
}

InputJournal::~InputJournal() = default;

void InputJournal::start(const std::string& runId, const std::string& calibrationId) {
  runId_ = runId;
  calibrationId_ = calibrationId;
  segmentNumber_ = 0;
  {
    std::lock_guard lock(mutex_);
    if (recovery_.recover && runId == recovery_.runId) {
      positions_ = recovery_.positions;
      sequences_ = recovery_.sequences;
      segmentNumber_ = static_cast<int>(recovery_.segments.size());
    } else {
      std::error_code ec;
      fs::remove(fs::path(config_.directory) / flushesName(runId), ec);
    }
    clean_ = false;
    writeCheckpoint();
  }
  openSegment();
}

void InputJournal::openSegment() {
  if (writer_) {
    if (config_.fsync != JournalFsync::kNever) writer_->sync();
    writer_.reset();
  }
  ++segmentNumber_;
  const std::string path = (fs::path(config_.directory) / segmentName(runId_, segmentNumber_)).string();
  writer_ = std::make_unique<telemetry::RawFileWriter>(path);
  if (!writer_->ok()) throw std::runtime_error("cannot create the journal segment " + path);
  lastSync_ = steadyMs();
  prune();
}

// Oldest first: other runs' segments (by modification time), then this run's (by number).
void InputJournal::prune() {
  struct Seg {
    bool current;
    fs::file_time_type time;
    int number;
    fs::path path;
    std::string run;
  };
  std::vector<Seg> segs;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(config_.directory, ec)) {
    std::string r;
    int n = 0;
    if (!e.is_regular_file() || !parseSegmentName(e.path().filename().string(), r, n)) continue;
    segs.push_back({r == runId_, e.last_write_time(ec), n, e.path(), r});
  }
  if (segs.size() <= static_cast<std::size_t>(config_.retainSegments)) return;
  std::sort(segs.begin(), segs.end(), [](const Seg& a, const Seg& b) {
    if (a.current != b.current) return !a.current;
    return a.current ? a.number < b.number : a.time < b.time;
  });
  std::size_t excess = segs.size() - static_cast<std::size_t>(config_.retainSegments);
  for (std::size_t i = 0; i < excess; ++i) {
    if (segs[i].current && segs[i].number == segmentNumber_) break;  // never the open one
    fs::remove(segs[i].path, ec);
    if (segs[i].current) {
      std::lock_guard lock(mutex_);
      pruned_ = true;
      dirty_ = true;
      writeCheckpoint();
    } else {
      bool last = true;
      for (std::size_t j = i + 1; j < segs.size(); ++j) last = last && segs[j].run != segs[i].run;
      if (last) fs::remove(fs::path(config_.directory) / flushesName(segs[i].run), ec);
    }
  }
}

bool InputJournal::append(std::span<const std::uint8_t> packet) {
  if (!writer_) return false;
  if (writer_->bytesWritten() + packet.size() > config_.segmentBytes && writer_->bytesWritten() > 0) openSegment();
  // fflush per packet: what was appended survives the process (SIGKILL); fsync per policy.
  const bool ok = writer_->write(packet) && writer_->flush();
  if (!ok) ++writeErrors_;
  if (config_.fsync == JournalFsync::kInterval) {
    const std::uint64_t now = steadyMs();
    if (now - lastSync_ >= static_cast<std::uint64_t>(std::llround(config_.fsyncIntervalS * 1000.0))) {
      writer_->sync();
      lastSync_ = now;
    }
  }
  return ok;
}

void InputJournal::markFlush(std::uint64_t packets) {
  std::ofstream out(fs::path(config_.directory) / flushesName(runId_), std::ios::app);
  out << packets << "\n";
  out.flush();
}

void InputJournal::sent(const std::string& topic, const PublishTag& tag) {
  std::lock_guard lock(mutex_);
  auto& seq = sequences_[topic];
  seq = std::max(seq, tag.sequence + 1);
  if (tag.spacecraft > 0) {
    auto& pos = positions_[tag.spacecraft];
    pos = std::max(pos, tag.position);
  }
  dirty_ = true;
}

void InputJournal::batchDone() {
  std::lock_guard lock(mutex_);
  if (dirty_) writeCheckpoint();
}

void InputJournal::closeClean() {
  if (writer_) {
    if (config_.fsync != JournalFsync::kNever) writer_->sync();
    else writer_->flush();
  }
  std::lock_guard lock(mutex_);
  clean_ = true;
  writeCheckpoint();
}

void InputJournal::writeCheckpoint() {
  const fs::path dir(config_.directory);
  const fs::path tmp = dir / "checkpoint.tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << "# staffd journal checkpoint (docs/journal.md)\n"
        << "run " << runId_ << "\n"
        << "calibration " << calibrationId_ << "\n"
        << "clean " << (clean_ ? 1 : 0) << "\n"
        << "pruned " << (pruned_ ? 1 : 0) << "\n";
    for (const auto& [sc, n] : positions_) out << "position " << sc << " " << n << "\n";
    for (const auto& [topic, n] : sequences_) out << "sequence " << topic << " " << n << "\n";
    out.flush();
    if (!out) {
      ++writeErrors_;
      return;
    }
  }
  std::error_code ec;
  fs::rename(tmp, dir / kCheckpoint, ec);
  if (ec) ++writeErrors_;
  dirty_ = false;
}

}  // namespace staff::transport
