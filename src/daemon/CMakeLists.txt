# staff_daemon: staffd's composition: the run mode (live or replay policy), the ingest stage
# (input threads, decode thread), the spacecraft workers with their Protobuf mapping
# (MessageBuilder) and restart re-prime, the status reporter, over the libraries below.
staff_add_library(daemon
  SOURCES ConfigReload.cpp Daemon.cpp DaemonContext.cpp DaemonQueues.cpp IngestStage.cpp
          JournalReprime.cpp
          LiveMode.cpp MessageBuilder.cpp ReplayMode.cpp SpacecraftWorker.cpp StatusReporter.cpp
          TopicSequencer.cpp MonitorMessages.cpp MonitorMetrics.cpp SpacecraftMonitors.cpp ControlService.cpp
  PUBLIC_DEPS staff::core staff::telemetry staff::calibration staff::pipeline staff::monitor_stage
              staff::proto staff::config
              staff::ops staff::net staff::journal Threads::Threads)
