// Paced replay of a raw packet file.
#include "transport/FileReplaySource.hpp"

#include <poll.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "telemetry/Crc16.hpp"
#include "telemetry/PacketDecoder.hpp"

namespace staff::transport {

std::optional<core::Tt2000Ns> trustedPacketTime(std::span<const std::uint8_t> packet) {
  if (packet.size() < telemetry::kPrimaryHeaderSize + telemetry::kSecondaryHeaderSize + telemetry::kCrcSize)
    return std::nullopt;
  const auto h = telemetry::parsePrimaryHeader(packet.data());
  if (!telemetry::primaryHeaderFixedFieldsValid(h) || h.totalLength() != packet.size()) return std::nullopt;
  const std::size_t body = packet.size() - telemetry::kCrcSize;
  if (telemetry::crc16CcittFalse(packet.first(body)) != telemetry::readBe16(packet.data() + body))
    return std::nullopt;
  const std::uint8_t* s = packet.data() + telemetry::kPrimaryHeaderSize;
  return core::cucToTt2000(core::CucTime{telemetry::readBe32(s), telemetry::readBe16(s + 4)});
}

FileReplaySource::FileReplaySource(const std::string& path, const ReplayOptions& options,
                                   ReplayProgressCallback progress)
    : path_(path),
      options_(options),
      callback_(std::move(progress)),
      in_(path, std::ios::binary),
      pacer_(options.speed, options.maxGapS) {
  options_.validate();
  if (!in_) throw std::runtime_error("cannot open " + path + ": " + std::strerror(errno));
  std::error_code ec;
  progress_.fileSize = std::filesystem::file_size(path, ec);
  if (ec) progress_.fileSize = 0;
  reader_ = std::make_unique<telemetry::RawFileReader>(in_);
  lastReport_ = ReplayPacer::Clock::now();  // the first progress report after one interval
}

bool FileReplaySource::done() const { return finished_.load() || stopFd_.isSignalled(); }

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
  if (!lastTrusted_) return !options_.start;
  return (!options_.start || *lastTrusted_ >= *options_.start) && (!options_.stop || *lastTrusted_ < *options_.stop);
}

bool FileReplaySource::readAhead() {
  std::span<const std::uint8_t> packet;
  std::uint64_t offset = 0;
  std::uint64_t scanned = 0;
  for (;;) {
    if (reader_->next(packet, offset)) {
      const auto trusted = trustedPacketTime(packet);
      if (!inBounds(trusted)) {
        progress_.bytesRead = offset + packet.size();
        ++progress_.outOfBounds;
        if (++scanned % 4096 == 0 && stopFd_.isSignalled()) return false;
        continue;
      }
      pending_.assign(packet.begin(), packet.end());
      pendingEnd_ = offset + packet.size();
      pendingDue_ = trusted ? pacer_.due(*trusted, ReplayPacer::Clock::now()) : ReplayPacer::Clock::now();
      ++packetsThisPass_;
      return true;
    }
    progress_.bytesRead = reader_->stats().bytesRead;
    if (reader_->inputError()) inputError_ = true;
    // A pass that yielded nothing would loop for ever without output: end instead.
    if (options_.loop != LoopMode::kLoop || packetsThisPass_ == 0 || inputError_) return false;
    const telemetry::RawReadStats total = readStats();
    previousPasses_ = total;
    in_.clear();
    in_.seekg(0);
    reader_ = std::make_unique<telemetry::RawFileReader>(in_);
    packetsThisPass_ = 0;
    lastTrusted_.reset();
    pacer_.reset();
    ++progress_.loops;
  }
}

void FileReplaySource::report(bool force) {
  if (!callback_) return;
  const auto now = ReplayPacer::Clock::now();
  if (!force && options_.progressInterval.count() > 0 && now - lastReport_ < options_.progressInterval) return;
  lastReport_ = now;
  callback_(progress_);
}

bool FileReplaySource::next(std::vector<std::uint8_t>& packet, int timeoutMs) {
  if (finished_.load() || stopFd_.isSignalled()) return false;
  if (!havePending_) {
    if (!readAhead()) {
      if (stopFd_.isSignalled()) return false;
      finished_.store(true);
      progress_.finished = true;
      report(true);
      return false;
    }
    havePending_ = true;
  }
  using Clock = ReplayPacer::Clock;
  const auto deadline = Clock::now() + std::chrono::milliseconds(timeoutMs < 0 ? 0 : timeoutMs);
  for (;;) {
    const auto now = Clock::now();
    if (pendingDue_ <= now) break;
    if (timeoutMs >= 0 && now >= deadline) return false;  // the packet stays pending
    auto until = timeoutMs >= 0 ? std::min(pendingDue_, deadline) : pendingDue_;
    auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(until - now);
    if (wait < until - now) wait += std::chrono::milliseconds(1);  // round up, never early
    pollfd p{stopFd_.fd(), POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(std::min<std::int64_t>(wait.count(), 1 << 30))) > 0) return false;
  }
  packet.swap(pending_);
  havePending_ = false;
  progress_.bytesRead = pendingEnd_;
  ++progress_.packets;
  report(false);
  return true;
}

}  // namespace staff::transport
