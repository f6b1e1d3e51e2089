// staff control ENDPOINT VERB: pause, resume, seek, pace or ask where a running staffd is
// (its control.endpoint; docs/operations.md "Replay control").
#include <google/protobuf/util/json_util.h>

#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <string>
#include <zmq.hpp>

#include "common/Args.hpp"
#include "config/ReplayOptions.hpp"
#include "core/Error.hpp"
#include "core/Time.hpp"
#include "net/CurveKeys.hpp"
#include "staff/Commands.hpp"
#include "staff/v1/control.pb.h"

namespace staff::cli {
namespace {

constexpr const char* kHelp =
    R"(usage: staff control ENDPOINT status|pause|resume|seek T|speed X|max [options]

Talks to a running staffd's control socket (control.endpoint in its configuration, or
staffd --control ENDPOINT), e.g. tcp://127.0.0.1:5557:

  status    where the replay is: state, speed, and per input file the time (UTC and TT2000 ns)
            and byte offset of the last packet handed to the pipelines
  pause     hold the replay: no packet is read and nothing is calibrated or published until
            resume (the reply comes once the output is held)
  resume    go on from where pause held it, at the current speed
  seek T    go to the first packets of time T (UTC ISO 8601 such as 2025-10-01T12:00:00Z, or
            TT2000 ns); backwards or forwards, each spacecraft starts a new segment there, and
            sample indices and sequences go on growing
  speed X   pace at X times the recorded rate (e.g. 1, 10, 0.5), or `max` (as fast as possible)

A live daemon answers status only (the other verbs get an error reply saying so).

  --timeout S              wait at most S seconds for the reply (default 5)
  --json                   print the reply as one JSON object (Protobuf JSON mapping)
  --curve-server-key FILE  the daemon's CURVE public key (the NAME.pub of its control.curve key)
  --curve-key NAME         this client's key pair NAME.secret / NAME.pub (staff keygen --out NAME),
                           NAME.pub being on the daemon's control.curve.allowed_clients

Exit status: 0 done; 1 the daemon refused the request (its error is printed); 2 a wrong command
line; 3 no reply within the timeout (nothing listening at ENDPOINT, or CURVE keys refused).
)";

const char* stateName(v1::ControlReply::State s) {
  switch (s) {
    case v1::ControlReply::LIVE:
      return "live";
    case v1::ControlReply::PLAYING:
      return "playing";
    case v1::ControlReply::PAUSED:
      return "paused";
    case v1::ControlReply::FINISHED:
      return "finished";
    default:
      return "unknown";
  }
}

void printReply(const v1::ControlReply& r) {
  std::string speed = r.max_speed() ? "max" : "";
  if (!r.max_speed()) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", r.speed());
    speed = buf;
  }
  if (r.mode() == v1::LIVE) {
    std::printf("state: live  run: %s\n", r.run_id().c_str());
  } else {
    std::printf("state: %s  speed: %s  run: %s\n", stateName(r.state()), speed.c_str(),
                r.run_id().c_str());
  }
  for (const auto& in : r.inputs()) {
    const std::string when = in.packet_tt2000_ns() != 0
                                 ? core::formatUtcIso(in.packet_tt2000_ns(), 3)
                                 : std::string("-");
    std::printf("input %s: packet %s (tt2000 %" PRId64 " ns), byte %" PRIu64, in.path().c_str(),
                when.c_str(), in.packet_tt2000_ns(), in.byte_offset());
    if (in.file_size() > 0)
      std::printf(
          " of %" PRIu64 " (%.1f%%)", in.file_size(),
          100.0 * static_cast<double>(in.byte_offset()) / static_cast<double>(in.file_size()));
    std::printf(", %" PRIu64 " packets, %" PRIu64 " seeks%s\n", in.packets(), in.seeks(),
                in.finished() ? ", finished" : "");
  }
  if (!r.detail().empty()) std::printf("%s\n", r.detail().c_str());
}

// The request the positionals ENDPOINT VERB [VALUE] ask for; throws UsageError.
v1::ControlRequest parseRequest(const std::vector<std::string>& pos) {
  const std::string& verb = pos[1];
  v1::ControlRequest req;
  const std::size_t wantArgs = (verb == "seek" || verb == "speed") ? 3 : 2;
  if (verb == "status")
    req.set_verb(v1::ControlRequest::STATUS);
  else if (verb == "pause")
    req.set_verb(v1::ControlRequest::PAUSE);
  else if (verb == "resume")
    req.set_verb(v1::ControlRequest::RESUME);
  else if (verb == "seek")
    req.set_verb(v1::ControlRequest::SEEK);
  else if (verb == "speed")
    req.set_verb(v1::ControlRequest::SPEED);
  else
    throw UsageError("unknown verb '" + verb + "': give status, pause, resume, seek T or speed X");
  if (pos.size() != wantArgs)
    throw UsageError(wantArgs == 3 ? verb + " takes one value (" +
                                         (verb == "seek" ? "a time" : "a factor or max") + ")"
                                   : verb + " takes no value");
  try {
    if (verb == "seek") req.set_seek_tt2000_ns(transport::parseTimeBound(pos[2], "seek"));
    if (verb == "speed") {
      const double x = transport::parseReplaySpeed(pos[2]);
      if (std::isfinite(x))
        req.set_speed(x);
      else
        req.set_max_speed(true);
    }
  } catch (const core::ConfigError& e) {
    throw UsageError(e.what());
  }
  return req;
}

// Sets up the REQ socket (CURVE when asked) and connects it; throws UsageError.
void connectRequester(zmq::socket_t& sock, const Args& args, const std::string& endpoint) {
  sock.set(zmq::sockopt::linger, 0);
  const auto serverKey = args.option("curve-server-key");
  const auto clientKey = args.option("curve-key");
  if (serverKey.has_value() != clientKey.has_value())
    throw UsageError("--curve-server-key and --curve-key go together");
  if (serverKey) transport::applyCurveClient(sock.handle(), *serverKey, *clientKey);
  try {
    sock.connect(endpoint);
  } catch (const zmq::error_t& e) {
    throw UsageError("cannot connect " + endpoint + ": " + e.what());
  }
}

// Sends the request and waits for the reply. Returns 0 with `reply` filled, or the exit status
// after the message on stderr (3: not sent or no reply in time, 1: not a ControlReply).
int exchange(zmq::socket_t& sock, const v1::ControlRequest& req, const std::string& endpoint,
             double timeoutS, v1::ControlReply& reply) {
  std::string payload;
  req.SerializeToString(&payload);
  if (!sock.send(zmq::buffer(payload), zmq::send_flags::dontwait)) {
    // REQ queues the request until connected; a refusal here means no pipe could take it.
    std::fprintf(stderr, "staff control: cannot send to %s\n", endpoint.c_str());
    return 3;
  }
  zmq_pollitem_t item{sock.handle(), 0, ZMQ_POLLIN, 0};
  const int polled = zmq_poll(&item, 1, static_cast<long>(std::llround(timeoutS * 1000.0)));
  zmq::message_t m;
  if (polled <= 0 || !sock.recv(m, zmq::recv_flags::dontwait)) {
    std::fprintf(stderr,
                 "staff control: no reply from %s within %g s (is staffd running with "
                 "control.endpoint there? with CURVE: are the keys the daemon's and allowed?)\n",
                 endpoint.c_str(), timeoutS);
    return 3;
  }
  if (!reply.ParseFromArray(m.data(), static_cast<int>(m.size()))) {
    std::fprintf(stderr, "staff control: the reply from %s is not a staff.v1.ControlReply\n",
                 endpoint.c_str());
    return 1;
  }
  return 0;
}

void printJson(const v1::ControlReply& reply) {
  std::string json;
  google::protobuf::util::JsonPrintOptions o;
  o.always_print_primitive_fields = true;
  (void)google::protobuf::util::MessageToJsonString(reply, &json, o);
  std::printf("%s\n", json.c_str());
}

}  // namespace

int controlCommand(int argc, char** argv) {
  Args args(argc, argv, 2, {"help", "json"}, {"timeout", "curve-server-key", "curve-key"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  const auto& pos = args.positionals();
  if (pos.size() < 2)
    throw UsageError("give ENDPOINT and a verb: status, pause, resume, seek T, speed X");
  const std::string& endpoint = pos[0];
  const std::string& verb = pos[1];
  const v1::ControlRequest req = parseRequest(pos);
  const double timeoutS = args.number("timeout", 5.0);
  if (!(timeoutS > 0.0) || !std::isfinite(timeoutS))
    throw UsageError("--timeout needs a positive number of seconds");

  zmq::context_t ctx;
  zmq::socket_t sock(ctx, zmq::socket_type::req);
  connectRequester(sock, args, endpoint);
  v1::ControlReply reply;
  if (const int status = exchange(sock, req, endpoint, timeoutS, reply); status != 0) return status;
  if (args.flag("json"))
    printJson(reply);
  else
    printReply(reply);
  if (!reply.ok()) {
    std::fprintf(stderr, "staff control: %s: %s\n", verb.c_str(), reply.error().c_str());
    return 1;
  }
  return 0;
}

}  // namespace staff::cli
