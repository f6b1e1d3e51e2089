# staff_daemon: staffd's composition: ingest, decode, the spacecraft workers with their Protobuf
# mapping (MessageBuilder), the status reporter, over the libraries below.
staff_add_library(daemon
  SOURCES Daemon.cpp MessageBuilder.cpp TopicSequencer.cpp MonitorMessages.cpp MonitorMetrics.cpp
          SpacecraftMonitors.cpp
  PUBLIC_DEPS staff::core staff::telemetry staff::calibration staff::pipeline staff::monitor_stage
              staff::proto staff::config
              staff::ops staff::net staff::journal Threads::Threads)
