# staff_config: the daemon configuration (proto/staff/v1/config.proto in text format, with the file
# and line of every error), the library configs it maps to (inputs, output, metrics, journal, CURVE
# key files), topic names, the calibration tables a configuration names. Protobuf only: no ZeroMQ,
# no prometheus-cpp (tests/architecture checks it), so the batch tools can read a configuration.
staff_add_library(config
  SOURCES DaemonConfig.cpp CalibrationOverrides.cpp DaemonCalibrations.cpp TextFormatLocation.cpp
          ReplayOptions.cpp Topics.cpp
          CurveServerConfig.cpp PublisherConfig.cpp ZmqSourceConfig.cpp MetricsConfig.cpp
          JournalConfig.cpp MonitorsConfig.cpp ControlConfig.cpp
  PUBLIC_DEPS staff::core staff::telemetry staff::calibration staff::pipeline staff::monitor_stage
              staff::proto)
