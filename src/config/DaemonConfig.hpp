// The daemon configuration: proto/staff/v1/config.proto read from text format, validated, mapped to
// the libraries' config structs. Every error names the file, the line and the fix.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "calibration/CalibrationParams.hpp"
#include "calibration/TransferFunctionSet.hpp"
#include "config/ControlConfig.hpp"
#include "config/JournalConfig.hpp"
#include "config/MetricsConfig.hpp"
#include "config/MonitorsConfig.hpp"
#include "config/PublisherConfig.hpp"
#include "config/ZmqSourceConfig.hpp"
#include "pipeline/SpacecraftPipeline.hpp"
#include "staff/v1/config.pb.h"
#include "telemetry/ApidMap.hpp"
#include "telemetry/StreamTracker.hpp"

namespace staff::transport {

// A configuration file that cannot be used: "FILE:LINE:COLUMN: problem (fix: ...)".
class ConfigFileError : public std::runtime_error {
 public:
  ConfigFileError(std::string file, int line, int column, const std::string& problem,
                  const std::string& fix);
  int line() const { return line_; }  // 1-based; 0 when unknown

 private:
  int line_ = 0;
};

// What staffd publishes and how often (the socket itself: PublisherConfig).
struct OutputSpec {
  double blockSeconds = 0.5;
  double dcCadenceS = 1.0;
  double spectraIntervalS = 4.0;
  int spectraNfftNbr = 256;
  int spectraNfftHbr = 1024;
  bool publishGse = true;
  double statusIntervalS = 1.0;
};

enum class LogLevel { kDebug, kInfo, kWarning, kError };

// tracker.idle_flush_s when not given: this much after the hold timeout
// (tracker.reorder_timeout_s).
inline constexpr double kIdleFlushAfterHoldS = 3.0;

struct DaemonConfig {
  std::string path;  // the file read
  std::vector<ZmqSourceConfig> inputs;
  telemetry::ApidMap apidMap;
  telemetry::TrackerConfig tracker;
  double reorderTimeoutS = 2.0;
  // Live: a spacecraft's science input silent this long ends its segment (0: never). Default
  // reorderTimeoutS + kIdleFlushAfterHoldS.
  double idleFlushS = 5.0;
  calibration::TransferFunctionConfig transferFunctions;
  std::string preset = "caa";
  calibration::CalibrationParams nbr;  // preset + overrides
  calibration::CalibrationParams hbr;
  double gseHighPassHz = 0.0;
  std::vector<pipeline::PipelineConfig> spacecraft;
  OutputSpec output;
  PublisherConfig publisher;
  MetricsConfig metrics;
  // Whether the file set output.endpoint and metrics.address (else they hold the defaults):
  // staffd --replay picks free ports for those left out (docs/operations.md).
  bool outputEndpointSet = false;
  bool metricsAddressSet = false;
  LogLevel logLevel = LogLevel::kInfo;
  bool logJson = false;
  int queuePacketsPerSpacecraft = 4096;
  std::uint64_t queueBytesPerSpacecraft = 8ull << 20;  // decode -> calibration, decoded octets
  std::uint64_t ingestQueueBytes = 16ull << 20;        // input -> decode, raw octets
  JournalConfig journal;                               // directory empty: no journal
  ControlConfig control;                               // endpoint empty: no control socket
  // fft.wisdom_file resolved: a path, or empty (off, and always with fft.effort ESTIMATE: wisdom
  // would replace the estimated plans by measured ones).
  std::string fftWisdomFile;
  MonitorsConfig monitors;            // the science monitors (docs/science-monitors.md)
  staff::v1::StaffdConfig effective;  // the proto with every default filled in

  // The spacecraft ids configured.
  std::vector<int> spacecraftIds() const;
};

// Reads and validates. `presetOverride` (from a command line) replaces calibration.preset.
DaemonConfig loadDaemonConfig(const std::string& path, const std::string& presetOverride = "");
// The built-in defaults, as if from an empty file (relative paths resolve against `baseDir`).
DaemonConfig defaultDaemonConfig(const std::string& baseDir = ".");
// Text format of the effective configuration.
std::string effectiveConfigText(const DaemonConfig& config);

}  // namespace staff::transport
