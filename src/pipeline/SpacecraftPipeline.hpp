// One spacecraft's calibration pipeline (composition only, no I/O): tracked telemetry in,
// calibrated samples in SCS, DSS, SR2 and GSE, spin-plane DC field and events out.
#pragma once

#include <array>
#include <complex>
#include <deque>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "calibration/Calibration.hpp"
#include "calibration/StreamingDeconvolver.hpp"
#include "frames/AttitudeHistory.hpp"
#include "frames/FrameChain.hpp"
#include "frames/SpinPhaseModel.hpp"
#include "pipeline/GseHighPass.hpp"
#include "pipeline/PipelineTypes.hpp"
#include "telemetry/TelemetryFrontEnd.hpp"

namespace staff::pipeline {

struct PipelineConfig {
  int spacecraft = 1;
  frames::FrameChainConfig chain;
  frames::SpinPhaseModelConfig spin;
  frames::AttitudeHistoryConfig attitude;
  calibration::DeconvolverOptions deconvolver;
  // Optional high-pass of the SR2 waveform before GSE (paper 5.7; docs/frames.md 7): -3 dB
  // frequency in Hz, 0 = off (the default). Delays the output by its own D samples (~1.3 s).
  double gseHighPassHz = 0.0;
  // Whether the GSE vectors (CalibratedSample::bGse, dcGse) are computed: false leaves them NaN
  // (kAttitudeMissing is set all the same) for a consumer that reads another frame only, such as
  // `staff calibrate --frame sr2` (two 3 x 3 products per sample, 2 % of its run).
  bool gseVectors = true;

  void validate() const;  // throws core::ConfigError
};

// The calibrations of one spacecraft at both rates (immutable, shareable between threads).
struct RateCalibrations {
  std::shared_ptr<const calibration::Calibration> nbr;
  std::shared_ptr<const calibration::Calibration> hbr;
  const std::shared_ptr<const calibration::Calibration>& get(core::BitRate r) const {
    return r == core::BitRate::kNbr ? nbr : hbr;
  }
};

// Data path per science sample: TM counts -> volts -> (fit phase from the spin model as known now)
// -> streaming deconvolver -> at output time, the spin phase re-evaluated (the Nkern/2 delay lets
// the next sun pulse arrive) -> SR2 = FrameChain.scsToSr2(phi) b_SCS, spin-plane DC field despun
// from the window's spin tone, GSE from the attitude. A segment start (gap, sequence jump, rate
// change) flushes the deconvolver, so the old segment's last samples come out with EDGE, then the
// new segment starts with the other rate's calibration if the rate changed. Order: samples come out
// in sampleIndex order, each exactly once. Latency: the deconvolver's. Not thread-safe: one thread
// per spacecraft.
class SpacecraftPipeline {
 public:
  SpacecraftPipeline(const PipelineConfig& config, RateCalibrations calibrations);

  // One released front-end item of this spacecraft.
  void push(const telemetry::FrontEndItem& item, PipelineOutput& out);
  // End of input: the current segment's remaining samples.
  void flush(PipelineOutput& out);
  // The input went silent (staffd's tracker.idle_flush_s): the current segment ends as at a gap
  // (its last samples flagged EDGE, SEGMENT_END) and the next science packet must open a new one
  // (the tracker's endSegment). Unlike flush(), the rate is remembered, so a resumption at the
  // other rate is still a MODE_CHANGE. No-op without an open segment.
  void closeSegment(PipelineOutput& out);
  // A replay seek (staffd's control socket): the current segment ends as in closeSegment(), and
  // the spin model and the attitude history start afresh (the next sun pulse and attitude packet
  // come from another time); the sample index and the segment numbering go on, so that nothing
  // after the seek is published under an index used before it.
  void seek(PipelineOutput& out);
  // Hands the output on in pieces: whenever `out` holds `chunkSamples` samples, sink(out) is called
  // and must consume and clear it (the daemon maps and publishes it). Without it, one CAA HBR FFT
  // block (12 290 samples, 3.7 MiB of CalibratedSample) is held at once per spacecraft.
  void setOutputChunk(std::size_t chunkSamples, std::function<void(PipelineOutput&)> sink);
  // New calibrations from the next segment start on (staffd's SIGHUP reload): the open segment
  // ends with the calibrations it began with; the deconvolvers are then rebuilt (planned) for the
  // new ones. A later call before that start replaces the pending ones.
  void setCalibrations(RateCalibrations next);
  bool calibrationsPending() const { return nextCalibrations_.has_value(); }
  // Builds both rates' deconvolvers now (FFTW planning, the direct/FFT crossover measurement)
  // instead of at the first packet of each rate: a live daemon does it before it is ready, so that
  // the first packets are not held up by it.
  void prepare();
  // Idle-time work of a live stream (StreamingDeconvolver::prepareNextBlock): the part of the next
  // packet's deconvolver block that the samples already received determine, so that the next push
  // costs less. A live daemon calls it when its queue has been empty for a while. False: nothing
  // prepared (no segment, not kLow, or the history is not all valid and phased).
  bool prepareNextBlock();
  // Deconvolver blocks of both rates computed from prepared parts so far.
  std::uint64_t preparedBlocks() const {
    return (nbr_ ? nbr_->preparedBlocks() : 0) + (hbr_ ? hbr_->preparedBlocks() : 0);
  }
  // The deconvolvers' latency mode from now on (StreamingDeconvolver::setLatency). A change to
  // kLow outputs the samples whose windows are already complete.
  void setLatency(calibration::DeconvolverLatency latency, PipelineOutput& out);

  // Samples already in volts (SCS), e.g. from `staff calibrate --volts-csv`: `startSegment` opens a
  // new segment (flushing the current one). `key` selects the calibration (its sample rate must be
  // the clock's).
  void pushVolts(core::BitRate key, bool startSegment, const core::SampleClock& clock,
                 std::span<const std::array<double, 3>> volts,
                 std::span<const core::QualityFlags> flags, PipelineOutput& out);
  // A sun pulse given directly (synthetic spin models); same handling as a sun-pulse packet.
  void addSunPulse(core::Tt2000Ns t, double periodS, PipelineOutput& out);

  int spacecraft() const { return config_.spacecraft; }
  std::uint64_t samplesIn() const { return samplesIn_; }
  std::uint64_t samplesOut() const { return samplesOut_; }
  std::optional<core::BitRate> currentRate() const { return rate_; }
  const frames::SpinPhaseModel& spinModel() const { return spin_; }
  const frames::FrameChain& chain() const { return chain_; }
  // Samples taken in but not yet output (the deconvolver's delay).
  std::uint64_t pending() const { return samplesIn_ - samplesOut_; }

 private:
  struct Span {  // consecutive samples of one packet, for time stamping the outputs
    std::int64_t segmentIndex0 = 0;  // index in the segment of the first sample
    int n = 0;
    core::SampleClock clock;
    std::uint64_t sampleIndex0 = 0;
  };
  // What despin and GSE take from the spin model and the attitude history for one sample, fixed
  // when the sample's deconvolver window completes: the moment a kLow deconvolver outputs it. A
  // deconvolver that outputs later (kThroughput FFT blocks, a live burst) gives the same result, as
  // sun pulses and attitudes that arrive in between are not seen by it (docs/frames.md 3).
  struct FrameState {
    frames::SpinPhase phase;                                // despin phase, its period and flags
    std::optional<core::Vec3<core::frame::GeiJ2000>> axis;  // spin axis in force (nullopt: none)
  };
  void fixFrameStates(std::int64_t segmentEnd);  // fixes the samples [fixedEnd_, segmentEnd)
  void onScience(const telemetry::TrackedScience& t, PipelineOutput& out);
  void beginSegment(core::BitRate rate, std::uint32_t segment,
                    const std::optional<telemetry::SegmentStart>& start, core::Tt2000Ns time,
                    PipelineOutput& out);
  void ingest(const core::SampleClock& clock, std::int64_t firstIndexInSegment,
              PipelineOutput& out);
  void endSegment(PipelineOutput& out);
  void stampPosition(PipelineEvent& e) const;
  void emit(const std::vector<calibration::CalOutputSample>& cal, PipelineOutput& out);
  void toGse(CalibratedSample&& s, const std::optional<core::Vec3<core::frame::GeiJ2000>>& axis,
             PipelineOutput& out);
  void releaseHighPassed(const Eigen::Vector3d& y, bool rightEdge, PipelineOutput& out);
  void drainHighPass(PipelineOutput& out);
  void finishGse(CalibratedSample& s, const Eigen::Vector3d& sr2ForGse,
                 const std::optional<core::Vec3<core::frame::GeiJ2000>>& axis);
  // SR2 -> GSE at t for the sample's spin axis: AttitudeHistory::sr2ToGse, exact on a fixed grid
  // of at most kGseRunNs that divides the GEI -> GSE node spacing, linear between (docs/frames.md).
  std::optional<Eigen::Matrix3d> sr2ToGseAt(
      core::Tt2000Ns t, const std::optional<core::Vec3<core::frame::GeiJ2000>>& axis);
  // sr2ToGseAt(t, axis).has_value(), without the interpolated matrix inside the current run (the
  // ATTITUDE_MISSING flag of a product that reads no GSE vector: PipelineConfig::gseVectors).
  bool hasSr2ToGseAt(core::Tt2000Ns t,
                     const std::optional<core::Vec3<core::frame::GeiJ2000>>& axis);
  void output(CalibratedSample&& s,
              PipelineOutput& out);    // append, count, hand a full chunk to sink_
  void appended(PipelineOutput& out);  // the same for a sample made in out.samples.back()
  // GSE (without the high-pass) for the sample emit made in out.samples.back(), then appended().
  void outputInPlace(const std::optional<core::Vec3<core::frame::GeiJ2000>>& axis,
                     PipelineOutput& out);
  calibration::StreamingDeconvolver& deconvolver(core::BitRate r);
  // The deconvolver output of one call: into cal_, full chunks on through emit() to `out`.
  calibration::DeconvolverOutput deconvolverOutput(PipelineOutput& out);

  PipelineConfig config_;
  RateCalibrations calibrations_;
  std::optional<RateCalibrations> nextCalibrations_;  // setCalibrations: from the next segment
  frames::FrameChain chain_;
  frames::SpinPhaseModel spin_;
  frames::AttitudeHistory attitude_;
  std::unique_ptr<calibration::StreamingDeconvolver> nbr_, hbr_;  // created on first use
  std::optional<core::BitRate> rate_;                             // rate of the current segment
  bool segmentOpen_ = false;             // the segment of rate_ takes samples (not closed)
  std::uint32_t segment_ = 0;            // current segment number (0: none yet)
  std::uint64_t segmentFirstIndex_ = 0;  // sampleIndex of the current segment's first sample
  std::uint64_t segmentSamples_ = 0;     // samples taken in the current segment
  std::uint64_t samplesIn_ = 0;          // samples taken since start
  std::uint64_t samplesOut_ = 0;         // samples output since start
  bool spinModelStarted_ = false;
  std::deque<Span> spans_;  // packets whose samples are not all output yet
  // Fixed, not yet output: segment indices from frameBase_, the FIFO's live part from
  // frameHead_ (one vector, compacted when the head passes its middle: a deque allocated and freed
  // a node every 8 samples).
  std::vector<FrameState> frameStates_;
  std::size_t frameHead_ = 0;
  std::int64_t frameBase_ = 0;  // segment index of frameStates_[frameHead_]
  std::int64_t fixedEnd_ = 0;   // samples of the segment whose FrameState is fixed
  std::unique_ptr<LinearPhaseHighPass> highPassNbr_, highPassHbr_;  // when gseHighPassHz > 0
  LinearPhaseHighPass* highPass_ = nullptr;                         // the current segment's
  std::uint64_t highPassPushed_ = 0;              // samples pushed into it in this segment
  std::deque<CalibratedSample> highPassPending_;  // waiting for their high-pass window
  CalibratedSample highPassScratch_;              // emit's sample on its way to highPassPending_
  std::deque<std::optional<core::Vec3<core::frame::GeiJ2000>>> highPassAxes_;  // their spin axes
  std::vector<calibration::CalInputSample> in_;                                // scratch
  std::vector<frames::SpinPhase> phases_;                                      // scratch
  struct GseRun {  // sr2ToGseAt: the run of times whose SR2 -> GSE is interpolated
    bool valid = false;
    Eigen::Vector3d axis;  // GEI J2000 spin axis of the run
    core::Tt2000Ns from = 0, to = 0;
    Eigen::Matrix3d atFrom;  // exact at `from`
    Eigen::Matrix3d perNs;   // (exact at `to` - atFrom) / (to - from)
  };
  GseRun gseRun_;
  static constexpr double kNoTone = std::numeric_limits<double>::quiet_NaN();
  std::array<std::complex<double>, 3> thetaTone_{
      {{kNoTone, kNoTone}, {kNoTone, kNoTone}, {kNoTone, kNoTone}}};
  // emit: thetaRad_ is theta of thetaTone_ (a pure function of the tone; NaN matches nothing)
  double thetaRad_ = 0.0;
  std::vector<calibration::CalOutputSample> cal_;  // scratch
  std::size_t chunkSamples_ = 0;                   // setOutputChunk: 0 = no sink
  std::function<void(PipelineOutput&)> sink_;      // setOutputChunk
};

}  // namespace staff::pipeline
