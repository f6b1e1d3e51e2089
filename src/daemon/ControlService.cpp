// Control requests to the replay controller.
#include "daemon/ControlService.hpp"

#include <cmath>
#include <limits>

#include "journal/ReplayController.hpp"

namespace staff::transport {
namespace {

void fillStatus(v1::ControlReply& r, const ReplayControlStatus& s) {
  r.set_mode(v1::REPLAY);
  switch (s.state) {
    case ReplayState::kPlaying:
      r.set_state(v1::ControlReply::PLAYING);
      break;
    case ReplayState::kPaused:
      r.set_state(v1::ControlReply::PAUSED);
      break;
    case ReplayState::kFinished:
      r.set_state(v1::ControlReply::FINISHED);
      break;
  }
  r.set_max_speed(!std::isfinite(s.speed));
  r.set_speed(std::isfinite(s.speed) ? s.speed : 0.0);
  for (const auto& in : s.inputs) {
    auto* x = r.add_inputs();
    x->set_path(in.path);
    x->set_packet_tt2000_ns(in.packetTime.value_or(0));
    x->set_byte_offset(in.byteOffset);
    x->set_file_size(in.fileSize);
    x->set_packets(in.packets);
    x->set_seeks(in.seeks);
    x->set_finished(in.finished);
    x->set_indexed_until_tt2000_ns(in.indexedUntil.value_or(0));
  }
}

}  // namespace

v1::ControlReply answerControl(const v1::ControlRequest& request, ReplayController* replay,
                               const std::string& runId) {
  v1::ControlReply r;
  r.set_run_id(runId);
  if (request.verb() == v1::ControlRequest::VERB_UNSPECIFIED ||
      !v1::ControlRequest::Verb_IsValid(request.verb())) {
    r.set_ok(false);
    r.set_error("unknown verb " + std::to_string(static_cast<int>(request.verb())) +
                ": give status, pause, resume, seek or speed");
  } else if (!replay) {
    r.set_mode(v1::LIVE);
    r.set_state(v1::ControlReply::LIVE);
    if (request.verb() == v1::ControlRequest::STATUS) {
      r.set_ok(true);
      r.set_detail("live input: nothing to pause, seek or pace");
    } else {
      r.set_ok(false);
      r.set_error(v1::ControlRequest::Verb_Name(request.verb()) +
                  " is for a replay (staffd --replay); a live daemon answers status only");
    }
    return r;
  } else {
    ReplayControlResult done;
    switch (request.verb()) {
      case v1::ControlRequest::STATUS:
        break;
      case v1::ControlRequest::PAUSE:
        done = replay->pause();
        break;
      case v1::ControlRequest::RESUME:
        done = replay->resume();
        break;
      case v1::ControlRequest::SEEK:
        done = replay->seek(request.seek_tt2000_ns());
        break;
      case v1::ControlRequest::SPEED:
        if (request.max_speed())
          done = replay->setSpeed(std::numeric_limits<double>::infinity());
        else if (!std::isfinite(request.speed()) || !(request.speed() > 0.0))
          done = {false, "speed must be a positive finite factor, or max_speed", ""};
        else
          done = replay->setSpeed(request.speed());
        break;
      default:
        break;
    }
    r.set_ok(done.ok);
    r.set_error(done.error);
    r.set_detail(done.detail);
  }
  if (replay)
    fillStatus(r, replay->status());
  else
    r.set_mode(v1::LIVE);
  return r;
}

}  // namespace staff::transport
