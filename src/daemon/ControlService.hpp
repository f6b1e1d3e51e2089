// The answers of staffd's control socket (docs/operations.md, "Replay control"): ControlRequest
// to the replay's ReplayController, or, live, status only.
#pragma once

#include <string>

#include "staff/v1/control.pb.h"

namespace staff::transport {

class ReplayController;

// `replay` null: a live daemon (status answered with mode LIVE, every other verb an error reply
// saying so). Otherwise each verb goes to the controller; a reply always carries the state after
// the request. Thread-safe as the controller is (the control server's thread calls it).
v1::ControlReply answerControl(const v1::ControlRequest& request, ReplayController* replay,
                               const std::string& runId);

}  // namespace staff::transport
