// staff record --from ENDPOINT --out FILE: records raw packets from ZeroMQ to raw packet files.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "common/Args.hpp"
#include "common/Json.hpp"
#include "common/SignalStop.hpp"
#include "net/ZmqPacketSource.hpp"
#include "staff/Commands.hpp"
#include "telemetry/RawFileReader.hpp"

namespace staff::cli {
namespace {

constexpr const char* kHelp =
    R"(usage: staff record --from ENDPOINT --out FILE [--rotate-mb N] [--sub [--subscribe PREFIX]]
                    [--bind | --connect] [--count N] [--force]

Writes every packet received on ENDPOINT (one packet per ZeroMQ message, the last frame of a
multipart message; ICD 1) to FILE as a raw packet file: packets concatenated as received.

  --from ENDPOINT    tcp://host:port or ipc:///path; by default a PULL socket bound there (senders
                     such as `staff replay --to` connect)
  --sub              a SUB socket connected to a publisher of packets instead
  --subscribe PREFIX SUB: only messages whose first frame starts with PREFIX (default: all)
  --bind, --connect  override the default of the socket kind
  --out FILE         the first file; with --rotate-mb the next ones are FILE.1, FILE.2, ... in
                     the order written (so `cat FILE FILE.1 FILE.2 ...` is the whole recording)
  --rotate-mb N      start the next file before one would exceed N MiB (N may be fractional);
                     a packet is never split between files
  --count N          stop after N packets
  --force            overwrite existing files (otherwise an existing file is an error)

SIGINT or SIGTERM stops the recording: the current file is flushed and closed, a JSON summary goes
to stderr and the exit status is 0. Files are flushed to the operating system once a second.
)";

std::string fileName(const std::string& base, int index) {
  return index == 0 ? base : base + "." + std::to_string(index);
}

// --from, --sub, --bind/--connect and --subscribe as the packet source's configuration.
transport::ZmqSourceConfig sourceConfigFromArgs(const Args& args) {
  transport::ZmqSourceConfig config;
  config.endpoint = args.require("from");
  config.kind = args.flag("sub") ? transport::SocketKind::kSub : transport::SocketKind::kPull;
  if (args.flag("bind") && args.flag("connect"))
    throw UsageError("give --bind or --connect, not both");
  if (args.flag("bind")) config.attach = transport::Attach::kBind;
  if (args.flag("connect")) config.attach = transport::Attach::kConnect;
  if (auto p = args.option("subscribe")) {
    if (!args.flag("sub")) throw UsageError("--subscribe needs --sub");
    config.subscribe = *p;
  }
  return config;
}

// The JSON summary on stderr at the end of a recording.
JsonObject recordSummary(const std::string& endpoint, const std::string& base, int fileIndex,
                         std::uint64_t packets, std::uint64_t totalBytes,
                         const transport::ZmqSourceStats& s) {
  JsonObject summary;
  summary.add("from", endpoint)
      .add("first_file", base)
      .add("last_file", fileName(base, fileIndex))
      .add("files", fileIndex + 1)
      .add("packets", packets)
      .add("bytes", totalBytes)
      .add("messages", s.messages)
      .add("multipart_messages", s.multipartMessages)
      .add("empty_messages", s.emptyPackets)
      .add("connections", s.connections)
      .add("disconnects", s.disconnects)
      .add("stopped_by_signal", stopRequested());
  return summary;
}

}  // namespace

int recordCommand(int argc, char** argv) {
  Args args(argc, argv, 2, {"help", "sub", "bind", "connect", "force"},
            {"from", "out", "rotate-mb", "subscribe", "count"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  if (!args.positionals().empty())
    throw UsageError("unexpected argument '" + args.positionals()[0] + "'");
  const transport::ZmqSourceConfig config = sourceConfigFromArgs(args);
  const std::string base = args.require("out");
  const double rotateMb = args.number("rotate-mb", 0.0);
  if (!(rotateMb >= 0.0) || !std::isfinite(rotateMb))
    throw UsageError("--rotate-mb needs a size in MiB > 0");
  const auto rotateBytes = static_cast<std::uint64_t>(std::llround(rotateMb * 1024.0 * 1024.0));
  const double countArg = args.number("count", 0.0);
  if (countArg < 0 || countArg != std::floor(countArg))
    throw UsageError("--count needs a whole number");
  const auto maxPackets = static_cast<std::uint64_t>(countArg);
  const bool force = args.flag("force");

  int fileIndex = 0;
  std::unique_ptr<telemetry::RawFileWriter> writer;
  std::uint64_t totalBytes = 0, packets = 0;
  auto open = [&](int index) -> bool {
    const std::string name = fileName(base, index);
    if (!force && std::filesystem::exists(name)) {
      std::fprintf(stderr, "staff record: %s exists (use --force to overwrite)\n", name.c_str());
      return false;
    }
    writer = std::make_unique<telemetry::RawFileWriter>(name);
    if (!writer->ok()) {
      std::fprintf(stderr, "staff record: cannot write %s\n", name.c_str());
      return false;
    }
    return true;
  };
  if (!open(0)) return 1;

  transport::ZmqPacketSource source(config);
  installStopSignals();
  using Clock = std::chrono::steady_clock;
  auto lastFlush = Clock::now();
  std::vector<std::uint8_t> packet;
  int status = 0;
  while (!stopRequested() && (maxPackets == 0 || packets < maxPackets)) {
    if (source.next(packet, 200)) {
      if (rotateBytes > 0 && writer->bytesWritten() > 0 &&
          writer->bytesWritten() + packet.size() > rotateBytes) {
        writer->flush();
        writer.reset();
        if (!open(++fileIndex)) {
          status = 1;
          break;
        }
      }
      if (!writer->write(packet)) {
        std::fprintf(stderr, "staff record: write to %s failed\n",
                     fileName(base, fileIndex).c_str());
        status = 1;
        break;
      }
      ++packets;
      totalBytes += packet.size();
    }
    if (Clock::now() - lastFlush >= std::chrono::seconds(1)) {
      if (writer) writer->flush();
      lastFlush = Clock::now();
    }
  }
  if (writer && !writer->flush()) status = 1;
  writer.reset();
  const JsonObject summary =
      recordSummary(source.endpoint(), base, fileIndex, packets, totalBytes, source.stats());
  std::fprintf(stderr, "%s\n", summary.str().c_str());
  return status;
}

}  // namespace staff::cli
