// Protobuf mapping of one spacecraft's pipeline output (docs/topics.md): waveform blocks in SR2 and
// GSE, the spin-plane DC field at a cadence, Welch spectra, events. No sockets: messages are
// appended to a vector for the caller to publish.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "config/DaemonConfig.hpp"
#include "daemon/TopicSequencer.hpp"
#include "pipeline/DcCadence.hpp"
#include "pipeline/PipelineTypes.hpp"
#include "pipeline/SpectraAccumulator.hpp"
#include "staff/v1/messages.pb.h"

namespace staff::transport {

struct OutgoingMessage {
  std::string topic;
  std::string payload;         // serialised protobuf
  std::uint64_t samples = 0;   // waveform samples in it (0 for other messages)
  std::string frame;           // "sr2" / "gse" for waveform blocks (metric label)
  std::uint64_t sequence = 0;  // header.sequence
  bool deterministic = true;   // a function of the input alone (false: PACKET_REJECTED, wall-clock
                               // coalesced; RUN_START)
};

// What every header carries besides the per-message fields.
struct HeaderContext {
  std::string runId;
  v1::Mode mode = v1::LIVE;
  std::string calibrationIdNbr;  // hex ids of the calibration in use per rate
  std::string calibrationIdHbr;
};

v1::Rate toProto(core::BitRate r);

// The fields every message header carries, the same for every topic: schema, spacecraft, rate,
// mode, run id, `sequence`, first sample time, sample rate, the rate's calibration id and the
// publication wall-clock time. The caller sets what is per topic (first_sample_index).
void stampHeader(v1::Header* h, int spacecraft, const HeaderContext& context,
                 std::uint64_t sequence, core::Tt2000Ns firstTime, core::BitRate rate);

// Stores: the open waveform blocks (SR2, GSE), the DC cadence and the spectra accumulator (shared
// with the batch products: pipeline::DcCadence, pipeline::SpectraAccumulator). A block is closed
// when full (block_seconds, and never above 64 KiB), at a segment end, at a gap in sample indices
// (GSE leaves out samples without attitude), or when the caller asks (live streams: after each
// packet, so no sample waits for a block to fill). Not thread-safe: one per spacecraft, on the
// spacecraft's worker thread; the TopicSequencer is shared and thread-safe.
class MessageBuilder {
 public:
  MessageBuilder(int spacecraft, const OutputSpec& output, HeaderContext context,
                 TopicSequencer& sequencer);
  ~MessageBuilder();

  // Maps one pipeline output. cutBlocks: close the open blocks at the end (live mode).
  void add(const pipeline::PipelineOutput& po, bool cutBlocks, std::vector<OutgoingMessage>& out);
  // A rejected packet attributed to this spacecraft (coalesced by the caller).
  void rejection(const std::string& reason, std::uint32_t apid, std::uint64_t countSoFar,
                 std::vector<OutgoingMessage>& out);
  // A new run began (journal configured): RUN_START with why it is new (not continued).
  void runStart(const std::string& reason, std::vector<OutgoingMessage>& out);
  // End of input: every open block and the last spectra.
  void finish(std::vector<OutgoingMessage>& out);

  // Last DC field published (for the status message); NaN before the first.
  double lastBPerpNt() const { return lastBPerp_; }
  double lastSpinPeriodS() const { return lastSpinPeriod_; }
  std::optional<core::BitRate> rate() const { return rate_; }
  // Where header.sequence comes from from now on (a re-prime stamps into a scratch one first).
  void setSequencer(TopicSequencer& sequencer) { sequencer_ = &sequencer; }
  // New calibration ids from the next SEGMENT_START mapped on (the pipeline's setCalibrations at
  // the same moment): that event carries them, and a CALIBRATION_CHANGE per rate whose id changes
  // follows it.
  void setNextCalibrationIds(std::string nbr, std::string hbr);
  // What changed at the last segment start that applied new ids (once; nullopt otherwise):
  // (previous NBR, previous HBR) ids.
  std::optional<std::pair<std::string, std::string>> takeAppliedCalibration();
  const HeaderContext& context() const { return ctx_; }

 private:
  struct Block;
  void header(v1::Header* h, const std::string& topic, std::uint64_t firstIndex,
              core::Tt2000Ns firstTime, core::BitRate rate);
  void closeBlock(Block& b, std::vector<OutgoingMessage>& out);
  void addSample(Block& b, const pipeline::CalibratedSample& s, const Eigen::Vector3d& v,
                 std::vector<OutgoingMessage>& out);
  void event(const pipeline::PipelineEvent& e, std::vector<OutgoingMessage>& out);
  void calibrationChange(const pipeline::PipelineEvent& e,
                         const std::pair<std::string, std::string>& previous,
                         std::vector<OutgoingMessage>& out);
  void spectra(const pipeline::SpectrumResult& r, std::vector<OutgoingMessage>& out);
  void flushSpectra(std::vector<OutgoingMessage>& out);  // the spectra completed so far as messages

  int sc_;
  OutputSpec output_;
  HeaderContext ctx_;
  std::optional<std::pair<std::string, std::string>> nextIds_;  // (NBR, HBR) from the next start
  std::optional<std::pair<std::string, std::string>> applied_;  // the ids they replaced
  TopicSequencer* sequencer_;       // header.sequence source (not owned)
  std::uint64_t lastSequence_ = 0;  // the sequence header() stamped last
  std::string topicSr2_, topicGse_, topicDc_, topicSpectra_, topicEvent_;
  std::unique_ptr<Block> sr2_, gse_;                   // open waveform blocks
  std::optional<core::BitRate> rate_;                  // rate of the current segment
  pipeline::DcCadence dcCadence_;                      // which samples carry the DC field
  pipeline::SpectraAccumulator spectra_;               // Welch over the spectra intervals
  std::vector<pipeline::SpectrumResult> spectraDone_;  // completed, not yet mapped (scratch)
  double lastBPerp_ = pipeline::kNaN;
  double lastSpinPeriod_ = pipeline::kNaN;
};

}  // namespace staff::transport
