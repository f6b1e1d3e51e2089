// Protobuf mapping of one spacecraft's science monitor results (monitors::MonitorStageOutput),
// beside MessageBuilder's mapping of the pipeline output: the topics staff.sc{N}.xcal,
// staff.sc{N}.waves and staff.sc{N}.noise (proto/staff/v1/messages.proto; docs/science-monitors.md,
// "Topics").
#pragma once

#include <string>
#include <vector>

#include "daemon/MessageBuilder.hpp"
#include "daemon/TopicSequencer.hpp"
#include "monitors/MonitorStage.hpp"
#include "staff/v1/messages.pb.h"

namespace staff::transport {

v1::XcalVerdict toProto(monitors::DcVerdict v);
v1::XcalBandVerdict toProto(monitors::BandVerdict v);
v1::PolarisationSense toProto(monitors::PolarisationSense s);

// What one MonitorStageOutput becomes: at most one xcal message (the DC comparisons and band
// comparisons decided, then the running statistics after them), one waves message per analysed
// cell, one noise message per judged interval. Deterministic (a function of the input alone), so a
// journal re-run reproduces them. Not thread-safe: one per spacecraft, on its worker thread; the
// TopicSequencer is shared and thread-safe.
class MonitorMessages {
 public:
  MonitorMessages(int spacecraft, HeaderContext context, TopicSequencer& sequencer);

  // `stage` gives the statistics and the configuration (bands, windows, FFT length).
  void add(const monitors::MonitorStageOutput& result, const monitors::MonitorStage& stage,
           std::vector<OutgoingMessage>& out);
  void setSequencer(TopicSequencer& sequencer) { sequencer_ = &sequencer; }

  // header.sequence replaced in a serialised message of one of the three topics (journal
  // re-prime, as Daemon's restamp does for the others); false when the topic is not one of them.
  static bool restamp(OutgoingMessage& m, std::uint64_t sequence);

 private:
  void header(v1::Header* h, const std::string& topic, core::Tt2000Ns firstTime,
              core::BitRate rate);
  void push(const std::string& topic, const google::protobuf::Message& msg,
            std::vector<OutgoingMessage>& out);
  void xcal(const monitors::MonitorStageOutput& r, const monitors::MonitorStage& stage,
            std::vector<OutgoingMessage>& out);
  void waves(const monitors::PolarisationCell& c, const monitors::MonitorStage& stage,
             std::vector<OutgoingMessage>& out);
  void noise(const monitors::NoiseResult& n, std::vector<OutgoingMessage>& out);

  int sc_;
  HeaderContext ctx_;
  TopicSequencer* sequencer_;  // not owned
  std::uint64_t lastSequence_ = 0;
  std::string topicXcal_, topicWaves_, topicNoise_;
};

}  // namespace staff::transport
