// Paced replay of a raw packet file.
#include "journal/FileReplaySource.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <streambuf>

#include "journal/ReplayController.hpp"
#include "telemetry/Crc16.hpp"
#include "telemetry/PacketDecoder.hpp"

namespace staff::transport {

std::optional<core::Tt2000Ns> trustedPacketTime(std::span<const std::uint8_t> packet) {
  if (packet.size() <
      telemetry::kPrimaryHeaderSize + telemetry::kSecondaryHeaderSize + telemetry::kCrcSize)
    return std::nullopt;
  const auto h = telemetry::parsePrimaryHeader(packet.data());
  if (!telemetry::primaryHeaderFixedFieldsValid(h) || h.totalLength() != packet.size())
    return std::nullopt;
  const std::size_t body = packet.size() - telemetry::kCrcSize;
  if (telemetry::crc16CcittFalse(packet.first(body)) != telemetry::readBe16(packet.data() + body))
    return std::nullopt;
  const std::uint8_t* s = packet.data() + telemetry::kPrimaryHeaderSize;
  return core::cucToTt2000(core::CucTime{telemetry::readBe32(s), telemetry::readBe16(s + 4)});
}

// A read-only streambuf over a file descriptor. Every read first waits in poll(2) for the file and
// the stop EventFd together: a stop ends the input (EOF) at once, whether the read would block (a
// FIFO without data, opened non-blocking so that even opening one without a writer does not block)
// or the file is always readable (/dev/zero, a huge file of garbage). `beforeRead` runs before each
// read (progress while the reader skips).
class FileReplaySource::PolledFile final : public std::streambuf {
 public:
  PolledFile(const std::string& path, int stopFd, std::function<void()> beforeRead)
      : fd_(::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC)),
        stopFd_(stopFd),
        beforeRead_(std::move(beforeRead)) {
    if (fd_ < 0) throw std::runtime_error("cannot open " + path + ": " + std::strerror(errno));
  }
  ~PolledFile() override { ::close(fd_); }
  PolledFile(const PolledFile&) = delete;
  PolledFile& operator=(const PolledFile&) = delete;

  bool stopped() const { return stopped_; }
  bool failed() const { return failed_; }  // a read error (not the end of the input)

 protected:
  int_type underflow() override {
    if (gptr() < egptr()) return traits_type::to_int_type(*gptr());
    const std::streamsize n = readSome(buf_, sizeof buf_);
    if (n <= 0) return traits_type::eof();
    setg(buf_, buf_, buf_ + n);
    return traits_type::to_int_type(*gptr());
  }
  // Straight into the caller's buffer (RawFileReader reads 64 KiB at a time); stops early only at
  // the end of the input or a stop, like a filebuf.
  std::streamsize xsgetn(char* s, std::streamsize n) override {
    std::streamsize got = 0;
    const std::streamsize buffered = std::min<std::streamsize>(n, egptr() - gptr());
    if (buffered > 0) {
      std::memcpy(s, gptr(), static_cast<std::size_t>(buffered));
      gbump(static_cast<int>(buffered));
      got = buffered;
    }
    while (got < n) {
      const std::streamsize r = readSome(s + got, static_cast<std::size_t>(n - got));
      if (r <= 0) break;
      got += r;
    }
    return got;
  }
  pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode) override {
    if (dir != std::ios_base::beg) return pos_type(off_type(-1));
    return seekpos(pos_type(off), std::ios_base::in);
  }
  pos_type seekpos(pos_type pos, std::ios_base::openmode) override {
    const off_t at =
        ::lseek(fd_, static_cast<off_t>(pos), SEEK_SET);  // fails on a FIFO: no loop there
    if (at < 0) return pos_type(off_type(-1));
    setg(buf_, buf_, buf_);
    return pos_type(at);
  }

 private:
  // Octets read into dst (> 0); 0 at the end of the input or after a stop; -1 on a read error.
  std::streamsize readSome(char* dst, std::size_t n) {
    if (stopped_ || failed_) return 0;
    if (beforeRead_) beforeRead_();
    for (;;) {
      pollfd p[2] = {{fd_, POLLIN, 0}, {stopFd_, POLLIN, 0}};
      if (::poll(p, 2, -1) < 0) {
        if (errno == EINTR) continue;
        failed_ = true;
        return -1;
      }
      if (p[1].revents & POLLIN) {
        stopped_ = true;
        return 0;
      }
      if (p[0].revents == 0) continue;
      const ssize_t r = ::read(fd_, dst, n);
      if (r > 0) return static_cast<std::streamsize>(r);
      if (r == 0) return 0;  // end of the file, or a FIFO's writer closed it
      if (errno == EAGAIN || errno == EINTR) continue;
      failed_ = true;
      return -1;
    }
  }

  int fd_;      // the file, O_NONBLOCK
  int stopFd_;  // the source's stop EventFd (not owned)
  std::function<void()> beforeRead_;
  bool stopped_ = false;  // a stop ended the input
  bool failed_ = false;   // a read failed
  char buf_[4096];        // for single-octet reads (underflow); bulk reads bypass it
};

FileReplaySource::FileReplaySource(const std::string& path, const ReplayOptions& options,
                                   ReplayProgressCallback progress)
    : path_(path),
      options_(options),
      callback_(std::move(progress)),
      pacer_(options.speed, options.maxGapS) {
  options_.validate();
  if (auto problem = telemetry::rawInputPathProblem(path))
    throw std::runtime_error(path + ": " + *problem);
  file_ = std::make_unique<PolledFile>(path, stopFd_.fd(), [this] {
    // Progress while the reader skips (no packet handed out meanwhile): the skipped octets so far.
    if (!reader_) return;
    const std::uint64_t skipped = readStats().skippedBytes;
    if (skipped == progress_.skippedBytes) return;
    progress_.skippedBytes = skipped;
    report(false);
  });
  in_ = std::make_unique<std::istream>(file_.get());
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode)) {
    progress_.fileSize = static_cast<std::uint64_t>(st.st_size);
    seekable_ = true;
  }
  reader_ =
      std::make_unique<telemetry::RawFileReader>(*in_, telemetry::RawInputPolicy::kSniffBytes);
  lastReport_ = ReplayPacer::Clock::now();  // the first progress report after one interval
}

FileReplaySource::~FileReplaySource() = default;

bool FileReplaySource::done() const {
  return finished_.load() || stopFd_.isSignalled();
}

telemetry::RawInputReport FileReplaySource::inputReport() const {
  telemetry::RawInputReport r;
  r.stats = readStats();
  r.head = firstHead_.empty() ? reader_->head() : std::span<const std::uint8_t>(firstHead_);
  r.validPackets = validPackets_;
  r.gaveUp = reader_->gaveUp();
  // Complete only when the input was read to its end (or to the reader's give-up), not stopped.
  r.end = finished_.load() && !interrupted_ ? telemetry::RawInputEnd::kComplete
                                            : telemetry::RawInputEnd::kInterrupted;
  return r;
}

telemetry::RawReadStats FileReplaySource::readStats() const {
  telemetry::RawReadStats s = previousPasses_;
  const auto& r = reader_->stats();
  s.bytesRead += r.bytesRead;
  s.packets += r.packets;
  s.skippedBytes += r.skippedBytes;
  s.resyncs += r.resyncs;
  s.truncatedTailBytes += r.truncatedTailBytes;
  return s;
}

bool FileReplaySource::inBounds(const std::optional<core::Tt2000Ns>& trusted) {
  if (trusted) lastTrusted_ = trusted;
  if (seekFloor_) {
    // After a seek: everything before the first packet of the seek's time or later is skipped.
    if (!trusted || *trusted < *seekFloor_) return false;
    seekFloor_.reset();
  }
  if (!lastTrusted_) return !options_.start;
  return (!options_.start || *lastTrusted_ >= *options_.start) &&
         (!options_.stop || *lastTrusted_ < *options_.stop);
}

bool FileReplaySource::readAhead() {
  std::span<const std::uint8_t> packet;
  std::uint64_t offset = 0;
  std::uint64_t scanned = 0;
  for (;;) {
    if (reader_->next(packet, offset)) {
      offset += readerBase_;
      const auto trusted = trustedPacketTime(packet);
      if (trusted) {
        ++validPackets_;
        index_.add(offset, *trusted);
      }
      if (!inBounds(trusted)) {
        progress_.bytesRead = offset + packet.size();
        ++progress_.outOfBounds;
        if (++scanned % 4096 == 0 && stopFd_.isSignalled()) return false;
        continue;
      }
      pending_.assign(packet.begin(), packet.end());
      pendingEnd_ = offset + packet.size();
      pendingTime_ = trusted;
      pendingDue_ =
          trusted ? pacer_.due(*trusted, ReplayPacer::Clock::now()) : ReplayPacer::Clock::now();
      ++packetsThisPass_;
      return true;
    }
    progress_.bytesRead = readerBase_ + reader_->stats().bytesRead;
    progress_.skippedBytes = readStats().skippedBytes;
    if (reader_->inputError() || file_->failed()) inputError_ = true;
    if (file_->stopped()) interrupted_ = true;
    // A pass that yielded nothing would loop for ever without output: end instead.
    if (options_.loop != LoopMode::kLoop || packetsThisPass_ == 0 || inputError_ || interrupted_)
      return false;
    in_->clear();
    if (!in_->seekg(0)) return false;  // not seekable (a FIFO): one pass only
    newReader(0);
    packetsThisPass_ = 0;
    lastTrusted_.reset();
    pacer_.reset();
    ++progress_.loops;
  }
}

void FileReplaySource::report(bool force) {
  if (!callback_) return;
  const auto now = ReplayPacer::Clock::now();
  if (!force && options_.progressInterval.count() > 0 &&
      now - lastReport_ < options_.progressInterval)
    return;
  lastReport_ = now;
  callback_(progress_);
}

void FileReplaySource::newReader(std::uint64_t offset) {
  const telemetry::RawReadStats total = readStats();
  if (firstHead_.empty()) firstHead_.assign(reader_->head().begin(), reader_->head().end());
  previousPasses_ = total;
  readerBase_ = offset;
  reader_ =
      std::make_unique<telemetry::RawFileReader>(*in_, telemetry::RawInputPolicy::kSniffBytes);
}

void FileReplaySource::setController(ReplayController* controller) {
  controller_ = controller;
  if (!controller_) return;
  slot_ = controller_->addInput(path_, progress_.fileSize, seekable_, &controlFd_);
  const auto cmd = controller_->command();
  seekRequests_ = cmd.seekRequests;
  speedRequests_ = cmd.speedRequests;
  if (cmd.speed != options_.speed) pacer_.setSpeed(cmd.speed, ReplayPacer::Clock::now());
}

void FileReplaySource::reportPosition() {
  if (!controller_) return;
  ReplayInputPosition p;
  p.packetTime = handedTime_;
  p.byteOffset = progress_.bytesRead;
  p.packets = progress_.packets;
  p.finished = progress_.finished;
  p.indexedUntil = index_.latest();
  controller_->report(slot_, p);
}

std::uint64_t FileReplaySource::applySeek(core::Tt2000Ns t, bool& skipping) {
  skipping = false;
  ++seekEpoch_;
  pacer_.reset();  // the schedule starts again at the first packet handed on after the seek
  lastTrusted_.reset();
  const auto from = seekable_ ? index_.seekOffset(t) : std::nullopt;
  if (from) {
    // Back (or forward within what was read): read again from the index's offset.
    in_->clear();
    if (in_->seekg(static_cast<std::streamoff>(*from))) {
      newReader(*from);
      havePending_ = false;
      seekFloor_ = t;
      return *from;
    }
  }
  // Forward past what was read: skip from here to the first packet of time >= t.
  skipping = true;
  if (havePending_ && pendingTime_ && *pendingTime_ >= t) {
    seekFloor_.reset();
    pendingDue_ = ReplayPacer::Clock::now();
    return pendingEnd_ - pending_.size();
  }
  havePending_ = false;
  seekFloor_ = t;
  return progress_.bytesRead;
}

void FileReplaySource::applyControl() {
  if (!controller_) return;
  controlFd_.drain();
  const ReplayController::Command cmd = controller_->command();
  const auto now = ReplayPacer::Clock::now();
  if (cmd.seekRequests != seekRequests_) {
    seekRequests_ = cmd.seekRequests;
    bool skipping = false;
    const std::uint64_t from = applySeek(cmd.seekTarget, skipping);
    controller_->seekApplied(slot_, seekRequests_, from, skipping);
  }
  if (cmd.paused && !holding_) {
    holding_ = true;
    heldAt_ = pacer_.position(now);
  } else if (!cmd.paused && holding_) {
    holding_ = false;
    pacer_.reanchor(heldAt_, now);
    if (havePending_) pendingDue_ = pendingTime_ ? pacer_.due(*pendingTime_, now) : now;
  }
  if (!holding_ && cmd.speedRequests != speedRequests_) {
    speedRequests_ = cmd.speedRequests;
    pacer_.setSpeed(cmd.speed, now);
    if (havePending_) pendingDue_ = pendingTime_ ? pacer_.due(*pendingTime_, now) : now;
  }
}

bool FileReplaySource::next(std::vector<std::uint8_t>& packet, int timeoutMs) {
  using Clock = ReplayPacer::Clock;
  const auto deadline = Clock::now() + std::chrono::milliseconds(timeoutMs < 0 ? 0 : timeoutMs);
  // Waits for the stop, a control request or `until` (a timeout); false after a stop.
  auto wait = [&](Clock::time_point until, bool forever) {
    const auto now = Clock::now();
    int ms = -1;
    if (!forever) {
      auto w = std::chrono::duration_cast<std::chrono::milliseconds>(until - now);
      if (w < until - now) w += std::chrono::milliseconds(1);  // round up, never early
      ms = static_cast<int>(std::clamp<std::int64_t>(w.count(), 0, 1 << 30));
    }
    pollfd p[2] = {{stopFd_.fd(), POLLIN, 0}, {controlFd_.fd(), POLLIN, 0}};
    ::poll(p, controller_ ? 2 : 1, ms);
    return !(p[0].revents & POLLIN);
  };
  for (;;) {
    if (finished_.load() || stopFd_.isSignalled()) return false;
    applyControl();
    if (holding_) {
      // Paused: nothing is read or handed on; a request or the stop wakes this up.
      if (timeoutMs >= 0 && Clock::now() >= deadline) return false;
      if (!wait(deadline, timeoutMs < 0)) return false;
      continue;
    }
    if (!havePending_) {
      if (!readAhead()) {
        if (stopFd_.isSignalled()) return false;
        finished_.store(true);
        progress_.finished = true;
        report(true);
        reportPosition();
        return false;
      }
      havePending_ = true;
    }
    const auto now = Clock::now();
    if (pendingDue_ <= now) break;
    if (timeoutMs >= 0 && now >= deadline) return false;  // the packet stays pending
    if (!wait(timeoutMs >= 0 ? std::min(pendingDue_, deadline) : pendingDue_, false)) return false;
  }
  packet.swap(pending_);
  havePending_ = false;
  progress_.bytesRead = pendingEnd_;
  if (pendingTime_) handedTime_ = pendingTime_;
  ++progress_.packets;
  report(false);
  reportPosition();
  return true;
}

}  // namespace staff::transport
