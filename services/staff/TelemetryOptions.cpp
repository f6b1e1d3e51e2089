// Shared telemetry command-line options.
#include "staff/TelemetryOptions.hpp"

#include <charconv>
#include <cstdio>
#include <cstdlib>

namespace staff::cli {

std::optional<int> spacecraftOption(const Args& args) {
  const auto s = args.option("sc");
  if (!s) return std::nullopt;
  int sc = 0;
  const char* end = s->data() + s->size();
  const auto [p, ec] = std::from_chars(s->data(), end, sc);
  if (ec != std::errc() || p != end || sc < 1)
    throw UsageError("--sc wants a spacecraft number (1, 2, ...), got '" + *s + "'");
  return sc;
}

telemetry::ApidMap apidMapFromArgs(const Args& args) {
  const auto specs = args.all("apid");
  if (specs.empty()) return telemetry::ApidMap::defaults();
  telemetry::ApidMap map;
  for (const std::string& s : specs) {
    const auto eq = s.find('=');
    const auto colon = s.find(':', eq == std::string::npos ? 0 : eq);
    if (eq == std::string::npos || colon == std::string::npos)
      throw UsageError("--apid wants APID=SC:KIND, e.g. 0x101=1:science, got '" + s + "'");
    char* end = nullptr;
    const long apid = std::strtol(s.substr(0, eq).c_str(), &end, 0);
    const long sc = std::strtol(s.substr(eq + 1, colon - eq - 1).c_str(), nullptr, 10);
    const std::string kind = s.substr(colon + 1);
    telemetry::PacketKind k;
    if (kind == "science")
      k = telemetry::PacketKind::kScience;
    else if (kind == "sun_pulse")
      k = telemetry::PacketKind::kSunPulse;
    else if (kind == "attitude")
      k = telemetry::PacketKind::kAttitude;
    else if (kind == "fgm")
      k = telemetry::PacketKind::kFgm;
    else
      throw UsageError("--apid kind must be science, sun_pulse, attitude or fgm, got '" + kind +
                       "'");
    if (apid < 0 || apid > 2047) throw UsageError("--apid APID must be 0..2047, got '" + s + "'");
    map.set(static_cast<std::uint16_t>(apid),
            telemetry::ApidEntry{static_cast<std::uint8_t>(sc), k});
  }
  return map;
}

telemetry::TrackerConfig trackerConfigFromArgs(const Args& args) {
  telemetry::TrackerConfig t;
  t.reorderWindowPackets = static_cast<int>(args.number("reorder-window", t.reorderWindowPackets));
  t.timeStepConfirmPackets =
      static_cast<int>(args.number("time-step-confirm", t.timeStepConfirmPackets));
  t.validate();
  return t;
}

telemetry::RawInputPolicy rawInputPolicyFromArgs(const Args& args) {
  telemetry::RawInputPolicy p;
  p.maxSkippedFraction = args.number("max-skipped-fraction", p.maxSkippedFraction);
  p.cutEndsAllowed = args.flag("allow-cut-ends");
  p.validate();
  return p;
}

bool rawInputPathUsable(const std::string& command, const std::string& path) {
  const auto problem = telemetry::rawInputPathProblem(path);
  if (problem)
    std::fprintf(stderr, "staff %s: %s: %s\n", command.c_str(), path.c_str(), problem->c_str());
  return !problem;
}

bool rawInputAcceptable(const std::string& command, const std::string& path,
                        const telemetry::RawFileReader& reader, std::uint64_t validPackets,
                        const telemetry::RawInputPolicy& policy) {
  telemetry::RawInputReport r;
  r.stats = reader.stats();
  r.head = reader.head();
  r.validPackets = validPackets;
  r.gaveUp = reader.gaveUp();
  const auto problem = telemetry::rawInputProblem(r, policy);
  if (problem)
    std::fprintf(stderr, "staff %s: %s: %s\n", command.c_str(), path.c_str(), problem->c_str());
  return !problem;
}

}  // namespace staff::cli
