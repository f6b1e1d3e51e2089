// Streaming sliding-kernel deconvolver: the direct/FFT choice, the sliding sums and the history.
#include "calibration/StreamingDeconvolver.hpp"

#include <algorithm>

#include "calibration/BlockCorrelator.hpp"
#include "calibration/WindowEmitter.hpp"
#include "calibration/WindowValues.hpp"
#include "core/Error.hpp"

namespace staff::calibration {

StreamingDeconvolver::StreamingDeconvolver(std::shared_ptr<const Calibration> calibration,
                                           const DeconvolverOptions& options)
    : calibration_(std::move(calibration)), options_(options) {
  STAFF_ASSERT(calibration_ != nullptr, "a calibration");
  options_.validate();
  const CalibrationParams& p = calibration_->params();
  nb_ = p.fit == FitModel::kSpinTone ? 3 : (p.fit == FitModel::kMean ? 1 : 0);
  uniformFit_ = nb_ > 0 && p.fitWeights != FitWeights::kWindow;
  const int n = p.nkern, d = p.nshift;
  if (options_.method != DeconvolverMethod::kDirect) {
    blocks_ = std::make_unique<BlockCorrelator>(*calibration_, options_, nb_,
                                                options_.latency == DeconvolverLatency::kLow);
    blockWindows_ = blocks_->blockWindows();
  } else {
    blockWindows_ = std::max(1, n / d);
  }
  emitter_ = std::make_unique<WindowEmitter>(*calibration_);
  values_ = std::make_unique<WindowValues>(d);
  if (options_.method == DeconvolverMethod::kAuto) {
    directThreshold_ =
        options_.directThreshold > 0 ? options_.directThreshold : blocks_->costModelThreshold();
  }
  reset();
  reserveHistory();
}

StreamingDeconvolver::~StreamingDeconvolver() = default;

std::uint64_t StreamingDeconvolver::preparedBlocks() const {
  return blocks_ ? blocks_->preparedBlocks() : 0;
}

std::int64_t StreamingDeconvolver::pruneThreshold() const {
  // Prune once this many samples are no longer needed: each prune moves the kept history (at most
  // about one FFT size m), so a threshold of m/2 costs about two sample moves per sample and keeps
  // the history below 1.5 m + a packet (it was 65536 + m, 7 MiB at CAA HBR: docs/performance.md).
  return std::max<std::int64_t>(
      4096, blocks_ ? blocks_->fftSize() / 2 : 2 * calibration_->params().nkern);
}

void StreamingDeconvolver::reserveHistory() {
  // The largest history between prunes: the threshold, the kept part (Nkern plus at most a block
  // of pending windows: the FFT size) and the newest packet (at most 4096 samples, ICD 4).
  // Reserved once so that growth never doubles a vector past it.
  const std::int64_t span =
      (blocks_ ? blocks_->fftSize() + calibration_->params().nshift
               : 2 * calibration_->params().nkern) +
      static_cast<std::int64_t>(emitter_->delay()) * calibration_->params().nshift;
  history_.reserve(static_cast<std::size_t>(pruneThreshold() + span + 4096));
}

void StreamingDeconvolver::setLatency(DeconvolverLatency latency) {
  options_.latency = latency;
  if (latency == DeconvolverLatency::kLow && blocks_) blocks_->buildSmallEngines();
}

void StreamingDeconvolver::reset() {
  history_.reset();
  nextWindow_ = 0;
  slideK_ = kNoSlide;
  if (blocks_) blocks_->forgetPrepared();
  emitter_->reset();
}

void StreamingDeconvolver::setFirstSampleNumber(std::int64_t n) {
  const std::int64_t d = calibration_->params().nshift;
  emitter_->setWindowOrigin(n >= 0 ? n / d : -((-n + d - 1) / d));  // floor(n / Nshift)
}

std::int64_t StreamingDeconvolver::completeWindows(bool final) const {
  const CalibrationParams& p = calibration_->params();
  const std::int64_t length = history_.length();
  if (final) return (length + p.nshift - 1) / p.nshift;
  const std::int64_t num = length - p.nkern + p.firstKept();
  return num < 0 ? 0 : num / p.nshift + 1;
}

std::int64_t StreamingDeconvolver::pending() const {
  return history_.length() - (nextWindow_ - emitter_->held()) * calibration_->params().nshift;
}

std::int64_t StreamingDeconvolver::completeSamples(std::int64_t length) const {
  const CalibrationParams& p = calibration_->params();
  const std::int64_t num = length - p.nkern + p.firstKept();
  const std::int64_t windows =
      std::max<std::int64_t>(0, (num < 0 ? 0 : num / p.nshift + 1) - emitter_->delay());
  return std::min(length, windows * p.nshift);
}

DeconvolverStatus StreamingDeconvolver::process(std::span<const CalInputSample> in,
                                                DeconvolverOutput out) {
  DeconvolverStatus st;
  history_.append(in);
  st.consumed = in.size();
  run(false, out, st);
  return st;
}

DeconvolverStatus StreamingDeconvolver::flush(DeconvolverOutput out) {
  DeconvolverStatus st;
  run(true, out, st);
  reset();
  return st;
}

bool StreamingDeconvolver::prepareNextBlock() {
  if (!blocks_ || !blocks_->hasPreparedEngines() || options_.latency != DeconvolverLatency::kLow)
    return false;
  return blocks_->prepare(history_, nextWindow_);
}

void StreamingDeconvolver::run(bool final, DeconvolverOutput& out, DeconvolverStatus& st) {
  std::vector<CalOutputSample>& samples = out.samples();
  std::size_t before = samples.size();
  const std::int64_t end = completeWindows(final);
  WindowValues& wv = *values_;
  while (nextWindow_ < end) {
    const std::int64_t avail = end - nextWindow_;
    const bool useFft =
        blocks_ && (options_.method == DeconvolverMethod::kFft ||
                    (options_.method == DeconvolverMethod::kAuto && avail >= directThreshold_));
    if (!final && options_.latency == DeconvolverLatency::kThroughput && blocks_ &&
        avail < blockWindows_)
      break;
    if (useFft) {
      const int count = static_cast<int>(std::min<std::int64_t>(avail, blockWindows_));
      if (!blocks_->computePrepared(history_, nextWindow_, count))
        blocks_->compute(history_, nextWindow_, count);
      for (int w = 0; w < count; ++w) {
        blocks_->load(w, history_, wv);
        if (uniformFit_) uniformSums(nextWindow_ + w, wv);
        emitter_->emit(nextWindow_ + w, wv, history_, samples);
        if (const std::size_t handed = out.handOnIfFull(); handed > 0) {
          st.produced += handed - before;
          before = 0;
        }
      }
      nextWindow_ += count;
    } else {
      directWindowValues(*calibration_, history_, nb_, nextWindow_, wv);
      emitter_->emit(nextWindow_, wv, history_, samples);
      ++nextWindow_;
    }
  }
  // A fit span holds its last windows until the segment ends (WindowEmitter).
  while (final && emitter_->finishOne(history_, samples)) {
    if (const std::size_t handed = out.handOnIfFull(); handed > 0) {
      st.produced += handed - before;
      before = 0;
    }
  }
  st.produced += samples.size() - before;
  prune();
}

void StreamingDeconvolver::prune() {
  // Keep from one window before the next window's start (the sliding sums subtract it), and with a
  // fit span from the oldest window the emitter holds.
  const std::int64_t keep = std::max<std::int64_t>(
      0, calibration_->windowStart(nextWindow_ - emitter_->held()) - calibration_->params().nshift);
  history_.dropBefore(keep, pruneThreshold());
}

void StreamingDeconvolver::uniformSums(std::int64_t k, WindowValues& wv) {
  // Sliding sums of the uniform-weight fit, re-anchored (recomputed exactly) every Nkern/Nshift
  // windows so that rounding never accumulates over long segments.
  const CalibrationParams& p = calibration_->params();
  const int n = p.nkern, d = p.nshift;
  const SampleHistory& h = history_;
  const std::int64_t length = h.length();
  auto add = [&](std::int64_t i, double sign) {
    if (i < 0 || i >= length) return;
    const std::size_t x = h.at(i);
    if (h.valid()[x] == 0.0) return;
    const Eigen::Vector3d b(1.0, h.cosines()[x], h.sines()[x]);
    if (nb_ == 3) {
      slideGram_ += sign * (b * b.transpose());
      for (int c = 0; c < 3; ++c) slideMoments_[c] += (sign * h.volts(c)[x]) * b;
    } else {
      slideGram_(0, 0) += sign;
      for (int c = 0; c < 3; ++c) slideMoments_[c](0) += sign * h.volts(c)[x];
    }
  };
  const std::int64_t s = calibration_->windowStart(k);
  const std::int64_t reanchorEvery = std::max(1, n / d);
  if (slideK_ != k - 1 || k - slideAnchor_ >= reanchorEvery) {
    slideGram_.setZero();
    for (auto& m : slideMoments_) m.setZero();
    for (std::int64_t i = s; i < s + n; ++i) add(i, 1.0);
    slideAnchor_ = k;
  } else {
    const std::int64_t sp = calibration_->windowStart(k - 1);
    for (std::int64_t i = sp; i < s; ++i) add(i, -1.0);
    for (std::int64_t i = sp + n; i < s + n; ++i) add(i, 1.0);
  }
  slideK_ = k;
  wv.sums.gram = slideGram_;
  wv.sums.moments = slideMoments_;
  wv.sums.validCount = h.validIn(s, s + n);
  wv.sums.phaseCount = h.phasedIn(s, s + n);
}

}  // namespace staff::calibration
