// Input journal: rotating raw packet files and the publish checkpoint (docs/journal.md).
#include "journal/InputJournal.hpp"

#include <fcntl.h>
#include <limits.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "calibration/TransferFunctionSet.hpp"
#include "core/Error.hpp"
#include "staff/v1/config.pb.h"
#include "telemetry/Crc16.hpp"
#include "telemetry/PacketDecoder.hpp"
#include "telemetry/RawFileReader.hpp"

namespace staff::transport {
namespace {

namespace fs = std::filesystem;

constexpr const char* kCheckpoint = "checkpoint";
constexpr const char* kCheckpointTmp = "checkpoint.tmp";

std::uint64_t steadyMs() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                        std::chrono::steady_clock::now().time_since_epoch())
                                        .count());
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

std::string flushesName(const std::string& run) {
  return "journal-" + run + ".flushes";
}

std::string hex64(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016" PRIx64, v);
  return buf;
}

std::string errnoText(int error) {
  return error == 0 ? "unknown error" : std::strerror(error);
}

// Whether a journalled packet is intact: header fields, length and CRC as when it was accepted.
bool intactPacket(std::span<const std::uint8_t> p) {
  if (p.size() < telemetry::kMinPacketSize) return false;
  const auto h = telemetry::parsePrimaryHeader(p.data());
  if (!telemetry::primaryHeaderFixedFieldsValid(h) || h.totalLength() != p.size()) return false;
  const std::size_t body = p.size() - telemetry::kCrcSize;
  return telemetry::crc16CcittFalse(p.first(body)) == telemetry::readBe16(p.data() + body);
}

// One segment read back: its intact packets from the start, up to the first octet that is not
// part of one (garbage, a damaged packet, a packet cut short).
struct SegmentScan {
  std::uint64_t size = 0;      // octets in the file
  std::uint64_t validEnd = 0;  // octets from the start that are intact packets
  std::string defect;          // what is at validEnd when validEnd < size
  bool reachedMark = false;    // the scan passed a packet boundary exactly at `mark`
  JournalPosition atMark;      // the running position there
};

// Scans `path` continuing the running `pos` (segment, octets, packets, hash); `mark` >= 0: the
// offset at which to record the position (the checkpointed end in the checkpoint's segment).
SegmentScan scanSegment(const std::string& path, JournalPosition& pos, std::int64_t mark) {
  SegmentScan s;
  std::error_code ec;
  s.size = fs::file_size(path, ec);
  std::ifstream in(path, std::ios::binary);
  telemetry::RawFileReader reader(in);
  std::span<const std::uint8_t> p;
  std::uint64_t offset = 0;
  pos.segmentBytes = 0;
  if (mark == 0) {
    s.reachedMark = true;
    s.atMark = pos;
  }
  while (reader.next(p, offset)) {
    if (offset != pos.segmentBytes) {
      s.defect = std::to_string(offset - pos.segmentBytes) +
                 " octets that frame as no packet at offset " + std::to_string(pos.segmentBytes);
      break;
    }
    if (!intactPacket(p)) {
      s.defect = "a damaged packet (CRC or header) at offset " + std::to_string(offset);
      break;
    }
    pos.hash = calibration::fnv1a(p.data(), p.size(), pos.hash);
    ++pos.packets;
    pos.segmentBytes += p.size();
    if (mark >= 0 && pos.segmentBytes == static_cast<std::uint64_t>(mark)) {
      s.reachedMark = true;
      s.atMark = pos;
    }
  }
  s.validEnd = pos.segmentBytes;
  if (s.defect.empty() && s.validEnd < s.size)
    s.defect = "a packet cut short (" + std::to_string(s.size - s.validEnd) +
               " octets) at offset " + std::to_string(s.validEnd);
  if (reader.inputError()) s.defect = "a read error at offset " + std::to_string(s.validEnd);
  return s;
}

}  // namespace

std::string InputJournal::segmentName(const std::string& runId, int number) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%06d", number);
  return "journal-" + runId + "-" + buf + ".dwp";
}

// About 165 lines: the recovery decision, one refusal after another in the order they are checked
// (checkpoint, run state, segments present, each segment's packets and hash, flush marks); each
// return says in recovery_.reason why the run cannot be continued (docs/journal.md).
InputJournal::InputJournal(const JournalConfig& config) : config_(config) {
  config_.validate();
  config_.checkDirectory();
  const fs::path dir(config_.directory);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return;  // no journal yet: start() creates the directory
  std::ifstream in(dir / kCheckpoint);
  if (!in) {
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      std::string r;
      int n = 0;
      if (parseSegmentName(e.path().filename().string(), r, n)) {
        recovery_.reason =
            "journal segments exist but no checkpoint (it is removed when a journal write fails): "
            "their run cannot be continued";
        break;
      }
    }
    return;
  }
  std::string line, run;
  bool clean = true, pruned = false, writeFailed = false, havePosition = false;
  JournalPosition need;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::string key;
    ss >> key;
    if (key == "run")
      ss >> run;
    else if (key == "clean")
      ss >> clean;
    else if (key == "calibration")
      ss >> recovery_.calibrationId;
    else if (key == "pipeline")
      ss >> recovery_.pipelineId;
    else if (key == "pruned")
      ss >> pruned;
    else if (key == "write_failed")
      ss >> writeFailed;
    else if (key == "journal") {
      std::string hash;
      havePosition = static_cast<bool>(ss >> need.segment >> need.segmentBytes >> need.packets >>
                                       need.flushes >> hash);
      if (havePosition) need.hash = std::strtoull(hash.c_str(), nullptr, 16);
    } else if (key == "position") {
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
  const std::string prefix = "run " + run + ": ";
  if (clean) {
    recovery_.reason = "run " + run + " ended cleanly";
    return;
  }
  if (writeFailed) {
    recovery_.reason = prefix + "a journal write failed, the journal is incomplete";
    return;
  }
  if (pruned) {
    recovery_.reason =
        prefix + "lost its first journal segments to retention (journal.retain_segments)";
    return;
  }
  if (!havePosition || need.segment < 1) {
    recovery_.reason =
        prefix + "the checkpoint does not say how much journal it needs (an older staffd wrote it)";
    return;
  }
  std::map<int, std::string> segs;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    std::string r;
    int n = 0;
    if (e.is_regular_file() && parseSegmentName(e.path().filename().string(), r, n) && r == run)
      segs[n] = e.path().string();
  }
  const int last = segs.empty() ? 0 : segs.rbegin()->first;
  for (int k = 1; k <= std::max(last, need.segment); ++k) {
    if (segs.count(k) == 0) {
      recovery_.reason = prefix + "journal segment " + std::to_string(k) + " is missing" +
                         (k <= need.segment ? " (the checkpoint needs segments 1.." +
                                                  std::to_string(need.segment) + ")"
                                            : " (after the checkpointed part)");
      return;
    }
  }
  // Every octet the checkpoint needs must read back as the packets written, with the same hash;
  // what follows (packets journalled after the last checkpoint) re-runs too, up to a torn write
  // at the very end, which is cut off at start().
  JournalPosition pos;
  for (int k = 1; k <= last; ++k) {
    pos.segment = k;
    const std::int64_t mark = k == need.segment ? static_cast<std::int64_t>(need.segmentBytes) : -1;
    const SegmentScan s = scanSegment(segs[k], pos, mark);
    const std::string where = "journal segment " + std::to_string(k);
    if (k < need.segment && !s.defect.empty()) {
      recovery_.reason =
          prefix + where + " is damaged: " + s.defect + ", within what the checkpoint needs";
      return;
    }
    if (k == need.segment) {
      if (s.size < need.segmentBytes) {
        recovery_.reason = prefix + where + " holds " + std::to_string(s.size) +
                           " octets, the checkpoint needs " + std::to_string(need.segmentBytes) +
                           ": it was cut short";
        return;
      }
      if (!s.reachedMark) {
        recovery_.reason = prefix + where + " is damaged: " + s.defect + ", within the " +
                           std::to_string(need.segmentBytes) + " octets the checkpoint needs";
        return;
      }
      JournalPosition at = s.atMark;
      at.flushes = need.flushes;
      if (!(at == need)) {
        recovery_.reason = prefix + "the journal does not hold what was written (" +
                           std::to_string(at.packets) + " packets, hash " + hex64(at.hash) +
                           "; the checkpoint says " + std::to_string(need.packets) +
                           " packets, hash " + hex64(need.hash) + "): it was altered";
        return;
      }
    }
    recovery_.segments.push_back(segs[k]);
    if (!s.defect.empty()) {
      if (k < last) {
        recovery_.reason = prefix + where + " is damaged after the checkpointed part (" + s.defect +
                           ") and later segments exist";
        recovery_.segments.clear();
        return;
      }
      recovery_.truncatedTailBytes = s.size - s.validEnd;  // a torn last write
    }
  }
  // One mark a line: "N" (a hold-timeout flush) or "N idle S" (spacecraft S's idle flush), after
  // N journalled packets. Only whole lines count (a torn last write is not a mark).
  std::ifstream fl(dir / flushesName(run));
  for (std::string markLine; std::getline(fl, markLine) && !fl.eof();) {
    std::istringstream ms(markLine);
    std::uint64_t n = 0;
    std::string kind;
    int sc = 0;
    if (!(ms >> n)) break;
    if (ms >> kind && !(kind == "idle" && ms >> sc && sc > 0)) break;
    recovery_.flushAfter.push_back(n);
    recovery_.flushSpacecraft.push_back(sc);
  }
  if (recovery_.flushAfter.size() < need.flushes) {
    recovery_.reason = prefix + "the flush marks file " + flushesName(run) + " holds " +
                       std::to_string(recovery_.flushAfter.size()) + " of the " +
                       std::to_string(need.flushes) + " marks the checkpoint needs";
    recovery_.segments.clear();
    return;
  }
  pos.flushes = recovery_.flushAfter.size();
  recovery_.checkpointed = need;
  recovery_.end = pos;
  recovery_.recover = true;
}

InputJournal::~InputJournal() {
  stopWriter();
}

void InputJournal::start(const std::string& runId, const std::string& calibrationId,
                         const std::string& pipelineId) {
  runId_ = runId;
  calibrationId_ = calibrationId;
  pipelineId_ = pipelineId;
  const fs::path dir(config_.directory);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir))
    throw std::runtime_error("journal.directory '" + config_.directory +
                             "' cannot be created: " + ec.message());
  const bool continuing = recovery_.recover && runId == recovery_.runId;
  if (continuing && recovery_.truncatedTailBytes > 0) {
    // The torn last write after the checkpointed part is cut off, so that the segment holds whole
    // packets only and the running hash covers it exactly.
    const std::string& lastSeg = recovery_.segments.back();
    const auto size = fs::file_size(lastSeg, ec);
    fs::resize_file(lastSeg, size - recovery_.truncatedTailBytes, ec);
    if (ec)
      throw std::runtime_error("journal.directory: cannot cut the torn end of " + lastSeg + ": " +
                               ec.message());
  }
  {
    std::lock_guard lock(mutex_);
    if (continuing) {
      positions_ = recovery_.positions;
      sequences_ = recovery_.sequences;
      position_ = recovery_.end;
    } else {
      fs::remove(dir / flushesName(runId), ec);
    }
    clean_ = false;
  }
  // The next segment (a continued run goes on with the number after its last one), then the
  // checkpoint: from now on it names the segments this run needs.
  if (!openSegment())
    throw std::runtime_error("journal.directory '" + config_.directory + "': " + failure());
  {
    std::lock_guard lock(mutex_);
    if (!writeCheckpoint())
      throw std::runtime_error("journal.directory '" + config_.directory +
                               "': cannot write the checkpoint: " + errnoText(errno) +
                               " (free space or fix the directory)");
  }
  writerThread_ = std::thread([this] { writerLoop(); });
}

// The checkpoints requested by batchDone(), written here so that their fsync (about 10 ms on this
// machine's ext4, docs/journal.md) never holds up the publisher's sender thread. Only the newest
// pending one is written; a write never replaces a newer checkpoint (writeFile's sequence).
void InputJournal::writerLoop() {
  std::unique_lock lock(mutex_);
  for (;;) {
    writerCv_.wait(lock, [this] { return pending_.has_value() || stopWriter_; });
    if (!pending_) return;  // stopping, nothing left to write
    Snapshot snap = std::move(*pending_);
    pending_.reset();
    lock.unlock();
    const bool ok = writeFile(snap);
    const int error = errno;
    lock.lock();
    if (!ok) failLocked("cannot write the checkpoint", error);
  }
}

void InputJournal::stopWriter() {
  {
    std::lock_guard lock(mutex_);
    stopWriter_ = true;
  }
  writerCv_.notify_all();
  if (writerThread_.joinable()) writerThread_.join();
}

bool InputJournal::openSegment() {
  if (writer_) {
    if (config_.fsync != JournalFsync::kNever && !writer_->sync()) {
      fail("cannot fsync journal segment " + std::to_string(position_.segment), errno);
      return false;
    }
    writer_.reset();
  }
  const int number = position_.segment + 1;
  const std::string path = (fs::path(config_.directory) / segmentName(runId_, number)).string();
  errno = 0;
  auto w = std::make_unique<telemetry::RawFileWriter>(path);
  if (!w->ok()) {
    const int error = errno;
    std::error_code ec;
    fs::remove(path, ec);
    fail("cannot create journal segment " + path, error);
    return false;
  }
  writer_ = std::move(w);
  {
    std::lock_guard lock(mutex_);
    position_.segment = number;
    position_.segmentBytes = 0;
    dirty_ = true;
  }
  lastSync_ = steadyMs();
  prune();
  return !failed_.load();
}

// Oldest first: other runs' segments (by modification time), then this run's (by number). A
// segment of this run goes only once the checkpoint says the run is pruned (it then needs none).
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
    if (segs[i].current && segs[i].number == position_.segment) break;  // never the open one
    if (segs[i].current) {
      std::lock_guard lock(mutex_);
      if (!pruned_) {
        pruned_ = true;
        dirty_ = true;
        if (!writeCheckpoint()) {
          failLocked("cannot write the checkpoint before retention removes a segment of this run",
                     errno);
          return;  // the checkpoint may still need it: kept
        }
      }
    }
    fs::remove(segs[i].path, ec);
    if (!segs[i].current) {
      bool last = true;
      for (std::size_t j = i + 1; j < segs.size(); ++j) last = last && segs[j].run != segs[i].run;
      if (last) fs::remove(fs::path(config_.directory) / flushesName(segs[i].run), ec);
    }
  }
}

bool InputJournal::append(std::span<const std::uint8_t> packet) {
  if (failed_.load() || !writer_) {
    if (writer_ && writer_->bytesWritten() == 0) {  // opened just before another write failed
      writer_.reset();
      std::error_code ec;
      fs::remove(fs::path(config_.directory) / segmentName(runId_, position_.segment), ec);
    }
    notWritten_.fetch_add(1);
    return false;
  }
  if (writer_->bytesWritten() > 0 &&
      writer_->bytesWritten() + packet.size() > config_.segmentBytes && !openSegment()) {
    notWritten_.fetch_add(1);
    return false;
  }
  // fflush per packet: what was appended survives the process (SIGKILL); fsync per policy.
  const std::uint64_t before = writer_->bytesWritten();
  errno = 0;
  if (!writer_->write(packet) || !writer_->flush()) {
    const int error = errno;
    // Whole packets only: the part that reached the file, and any buffered rest, is taken back;
    // a segment this write would have begun is removed (a failing write never leaves a segment).
    writer_->truncate(before);
    std::string what = "cannot write journal segment " + std::to_string(position_.segment);
    if (before == 0) {
      writer_.reset();
      std::error_code ec;
      fs::remove(fs::path(config_.directory) / segmentName(runId_, position_.segment), ec);
      what += " (removed: it held no packet)";
    }
    fail(what, error);
    notWritten_.fetch_add(1);
    return false;
  }
  {
    std::lock_guard lock(mutex_);
    position_.segmentBytes = writer_->bytesWritten();
    ++position_.packets;
    position_.hash = calibration::fnv1a(packet.data(), packet.size(), position_.hash);
    dirty_ = true;
  }
  if (config_.fsync == JournalFsync::kInterval) {
    const std::uint64_t now = steadyMs();
    if (now - lastSync_ >=
        static_cast<std::uint64_t>(std::llround(config_.fsyncIntervalS * 1000.0))) {
      if (!writer_->sync())
        fail("cannot fsync journal segment " + std::to_string(position_.segment), errno);
      lastSync_ = now;
    }
  }
  return true;
}

void InputJournal::markFlush(std::uint64_t packets, int idleSpacecraft) {
  if (failed_.load()) return;
  std::ofstream out(fs::path(config_.directory) / flushesName(runId_), std::ios::app);
  errno = 0;
  if (idleSpacecraft > 0)
    out << packets << " idle " << idleSpacecraft << "\n";
  else
    out << packets << "\n";
  out.flush();
  if (!out) {
    fail("cannot write the flush marks file " + flushesName(runId_), errno);
    return;
  }
  std::lock_guard lock(mutex_);
  ++position_.flushes;
  dirty_ = true;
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
  {
    std::lock_guard lock(mutex_);
    if (!dirty_ || failed_.load()) return;
    pending_ = snapshotLocked();  // what was sent up to now; a newer batch replaces it
  }
  writerCv_.notify_one();
}

void InputJournal::closeClean() {
  stopWriter();  // writes what is pending first
  if (failed_.load())
    return;  // the checkpoint says write_failed (or is gone): a new run follows anyway
  if (writer_) {
    if (config_.fsync != JournalFsync::kNever)
      writer_->sync();
    else
      writer_->flush();
  }
  std::lock_guard lock(mutex_);
  clean_ = true;
  if (!writeCheckpoint()) failLocked("cannot write the clean-stop checkpoint", errno);
}

std::string InputJournal::failure() const {
  std::lock_guard lock(mutex_);
  return failure_;
}

JournalPosition InputJournal::position() const {
  std::lock_guard lock(mutex_);
  return position_;
}

void InputJournal::fail(const std::string& what, int error) {
  std::lock_guard lock(mutex_);
  failLocked(what, error);
}

void InputJournal::failLocked(const std::string& what, int error) {
  if (failed_.load()) return;
  failure_ = error == 0 ? what : what + ": " + errnoText(error);
  failed_.store(true);
  // A segment opened (at rotation) but not yet written holds no packet: nothing will be appended
  // to it now, so it goes (a failed journal leaves no empty segment, whichever write failed).
  if (position_.segment > 0 && position_.segmentBytes == 0) {
    std::error_code ec;
    if (fs::remove(fs::path(config_.directory) / segmentName(runId_, position_.segment), ec))
      failure_ += "; the empty segment " + std::to_string(position_.segment) + " was removed";
  }
  // A restart must not continue this run: the checkpoint says so, or, when even that cannot be
  // written (the disk is full), it is removed (unlink needs no space).
  if (!writeCheckpoint()) {
    std::lock_guard fileLock(fileMutex_);
    std::error_code ec, tmpError;
    fs::remove(fs::path(config_.directory) / kCheckpoint, ec);
    fs::remove(fs::path(config_.directory) / kCheckpointTmp, tmpError);
    failure_ += ec ? "; the checkpoint could not be removed either: " + ec.message()
                   : "; the checkpoint was removed (a restart starts a new run)";
  }
}

InputJournal::Snapshot InputJournal::snapshotLocked() {
  std::ostringstream out;
  out << "# staffd journal checkpoint (docs/journal.md)\n"
      << "run " << runId_ << "\n"
      << "calibration " << calibrationId_ << "\n"
      << "pipeline " << pipelineId_ << "\n"
      << "clean " << (clean_ ? 1 : 0) << "\n"
      << "pruned " << (pruned_ ? 1 : 0) << "\n"
      << "write_failed " << (failed_.load() ? 1 : 0) << "\n"
      << "journal " << position_.segment << " " << position_.segmentBytes << " "
      << position_.packets << " " << position_.flushes << " " << hex64(position_.hash) << "\n";
  for (const auto& [sc, n] : positions_) out << "position " << sc << " " << n << "\n";
  for (const auto& [topic, n] : sequences_) out << "sequence " << topic << " " << n << "\n";
  dirty_ = false;
  return Snapshot{out.str(), ++snapshots_, failed_.load()};
}

bool InputJournal::writeCheckpoint() {
  return writeFile(snapshotLocked());
}

// write(2) the whole text to a temporary file, fsync it (unless fsync NEVER), rename it over the
// checkpoint: a reader sees the old or the new checkpoint, never a part. A snapshot older than the
// last one written is not written (a flag such as write_failed never goes back). errno tells a
// failure.
bool InputJournal::writeFile(const Snapshot& snap) {
  std::lock_guard fileLock(fileMutex_);
  // Never an older state over a newer one; and once the journal failed, never a state from before
  // the failure: the writer thread may hold one taken just before it, and writing it after the
  // failure's checkpoint was removed would make the run look continuable (found by the disk-full
  // test: the removed segment's space let that older checkpoint be written).
  if (snap.sequence <= written_ || (failed_.load() && !snap.failed)) return true;
  const fs::path dir(config_.directory);
  const std::string tmp = (dir / kCheckpointTmp).string();
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return false;
  bool ok = true;
  const std::string& text = snap.text;
  for (std::size_t done = 0; ok && done < text.size();) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    ok = n > 0;
    if (ok) done += static_cast<std::size_t>(n);
  }
  if (ok && config_.fsync != JournalFsync::kNever) ok = ::fsync(fd) == 0;
  int error = errno;
  if (::close(fd) != 0 && ok) {
    ok = false;
    error = errno;
  }
  if (ok && ::rename(tmp.c_str(), (dir / kCheckpoint).c_str()) != 0) {
    ok = false;
    error = errno;
  }
  if (!ok) {
    ::unlink(tmp.c_str());
    errno = error;
    return false;
  }
  written_ = snap.sequence;
  return true;
}

}  // namespace staff::transport
