// StreamSimulator: the streaming forward model of `staff sim`, the inverse of the calibration:
// field in GSE -> SR2 -> spinning DSS -> SCS -> transfer function -> volts -> ADC -> delta encoder
// -> CCSDS packets, with sun-pulse and attitude packets in emission order, and the truth.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "frames/AttitudeHistory.hpp"
#include "frames/FrameChain.hpp"
#include "simulation/FieldModel.hpp"
#include "simulation/PacketAssembler.hpp"
#include "simulation/ResponseFilter.hpp"
#include "simulation/ScenarioSpec.hpp"
#include "simulation/SimTypes.hpp"
#include "simulation/SunPulseTrain.hpp"

namespace staff::simulation {

// Impulse-response tail kept in the overlap of each block, in slowest-pole time constants:
// e^-30 ~ 1e-13 of the peak, below the rounding of the FFT itself.
inline constexpr double kTailTimeConstants = 30.0;

// Steps per block, at the oversampled rate F = M fs of the current rate segment
// (docs/simulation.md):
//  1. t_j = segment start + j / F (exact rational clock); B_GSE(t_j) from FieldModel.
//  2. B_SR2 = R(t_j)^T B_GSE, R = AttitudeHistory::sr2ToGse(t_j) (the pipeline's own class, fed the
//     attitudes the packets carry, ICD 9 GSE construction).
//  3. B_SCS = K Rz(-phi(t_j)) B_SR2 with K = (DSS_to_SRS SCS_to_DSS)^-1 from the FrameChain: the
//     inverse of SR2 = Rz(phi) DSS_to_SRS SCS_to_DSS SCS; phi from the SunPulseTrain (ICD 9).
//  4. volts = the unit's alpha(f) (InstrumentModelParams::unit) applied as a continuous-time filter
//     (ResponseFilter, overlap-save blocks whose overlap holds kTailTimeConstants of the slowest
//     pole), plus input-referred sensor noise shaped the same way.
//  5. Every M-th oversampled output is an ADC sample: 16-bit counts, clipped; PacketAssembler cuts
//     packets (on-board delta encoder), decides losses.
//  6. Before a science packet (emitted when its last sample is taken) go the sun-pulse,
//     attitude and FGM packets due by then (an FGM packet is emitted at its last vector's time).
//  FGM (scenario fgm, ICD 10): vectors at the FGM clock, packet j's first vector at
//  start + j n period rounded to the CUC tick (the time its packet carries) and the others
//  period after each other (as the decoder dates them); each the field of FieldModel below
//  0.45 x the FGM rate (DC, waves, turbulence) with the planted errors of FgmSpec, in float.
// Rate switches start a new segment (new clock at the switch time, new filter); the filter's
// state across a switch is not modelled (the new segment starts as if its filter had always been
// in). Segment starts and the scenario start are on CUC ticks, so whole-second packets carry
// their sample times exactly.
//
// Stores: the field model (immutable), the sun pulses within a few spins of the block (deque),
// the attitude history (the scenario's changes), one segment's filter and O(L) block buffers,
// the samples of the packet being filled. Memory is constant in the scenario's duration.
// Latency: one block (about a minute of data at NBR). Not thread-safe.
class StreamSimulator {
 public:
  explicit StreamSimulator(const ScenarioSpec& spec, const StreamGeometry& geometry = {});
  ~StreamSimulator();
  StreamSimulator(const StreamSimulator&) = delete;
  StreamSimulator& operator=(const StreamSimulator&) = delete;

  // Computes one block and appends its packets (emission order) and the truth of the samples
  // whose packets are complete (sample order). Returns false once everything was produced.
  bool next(SimBatch& out);
  bool done() const { return finished_; }
  // Fraction of the samples produced.
  double fraction() const;

  const SimCounters& counters() const { return counters_; }
  const ScenarioSpec& spec() const { return spec_; }
  core::Tt2000Ns start() const { return start_; }
  core::Tt2000Ns end() const { return end_; }
  std::uint64_t totalSamples() const { return totalSamples_; }
  // Items held between calls (pulses, truth of the packet being filled): bounded, for tests.
  std::size_t retainedItems() const;

 private:
  struct Segment {
    core::BitRate rate = core::BitRate::kNbr;
    core::Tt2000Ns start = 0;
    std::int64_t samples = 0;  // samples with time < segment end
  };
  struct AttitudeEvent {
    core::Tt2000Ns time = 0;
    double raDeg = 0.0, decDeg = 0.0;
  };
  void openSegment();
  void runBlock(SimBatch& out);
  void sampleBlock(SimBatch& out, const Segment& seg, std::int64_t kStart, std::int64_t kCount,
                   int history, std::vector<SimPacket>& made);
  // Emits the science packet just made (after the pulses and attitudes due by its emission time)
  // and releases the truth of its samples.
  void finishPacket(SimBatch& out, std::vector<SimPacket>& made);
  // Sun-pulse and attitude packets with emission time <= upTo (and before the end), time order.
  void emitDue(core::Tt2000Ns upTo, SimBatch& out);
  // The next attitude packet time after t (repeats and changes), none at or past the end.
  std::optional<core::Tt2000Ns> nextAttitudeAfter(core::Tt2000Ns t) const;
  // FGM packet nextFgm_: its first vector's time, vector count and emission time.
  struct FgmPacketPlan {
    core::Tt2000Ns first = 0, emit = 0;
    int n = 0;
    std::int64_t firstIndex = 0;  // index of its first vector in the scenario
  };
  FgmPacketPlan fgmPlan() const;
  SimPacket makeFgm(const FgmPacketPlan& plan);

  ScenarioSpec spec_;
  StreamGeometry geometry_;
  frames::FrameChain chain_;
  Eigen::Matrix3d srsToScs_;              // K = (DSS_to_SRS SCS_to_DSS)^-1
  core::Tt2000Ns start_ = 0, end_ = 0;    // scenario start (on a CUC tick) and end
  std::vector<Segment> segments_;         // rate segments
  std::vector<AttitudeEvent> attitudes_;  // initial attitude and changes (CUC-rounded times)
  frames::AttitudeHistory attitude_;      // those, for SR2 <-> GSE
  FieldModel field_;
  SunPulseTrain pulses_;
  PacketAssembler assembler_;
  std::uint64_t noiseKey_ = 0;  // counter-based noise key

  // Current segment.
  std::size_t segmentIndex_ = 0;  // into segments_; == size() when all done
  bool segmentOpen_ = false;
  int oversampling_ = 1;                 // M
  core::SampleClock clock_, overClock_;  // fs and F = M fs, from the segment start
  std::unique_ptr<ResponseFilter> filter_;
  std::int64_t nextSample_ = 0;  // segment index of the next sample to produce
  std::size_t pulseCursor_ = 0;  // SunPulseTrain::phaseAt hint

  // Block buffers (L each).
  std::array<std::vector<double>, 3> in_, white_;  // SCS nT, unit white noise
  std::array<std::vector<double>, 3> out_;         // V volts
  std::vector<Eigen::Vector3d> gse_;               // total field, GSE
  std::vector<double> phi_;                        // spin phase

  std::vector<TruthSample> pending_;          // truth of the packet being filled
  std::int64_t nextPulse_ = 0;                // number of the next sun pulse to emit
  core::Tt2000Ns nextAttitudeTime_ = 0;       // next attitude packet
  bool haveAttitude_ = true;                  // nextAttitudeTime_ is inside the scenario
  core::Tt2000Ns lastEmit_ = 0;               // latest emission time so far
  std::int64_t fgmVectors_ = 0;               // FGM vectors in the scenario (0: no FGM)
  std::int64_t nextFgm_ = 0;                  // number of the next FGM packet
  std::uint64_t fgmNoiseKey_ = 0;             // counter-based FGM noise key
  std::vector<std::array<float, 3>> fgmBuf_;  // the vectors of the FGM packet being made
  std::uint64_t totalSamples_ = 0;
  bool finished_ = false;
  SimCounters counters_;
};

}  // namespace staff::simulation
