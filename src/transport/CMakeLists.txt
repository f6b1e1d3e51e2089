# staff_transport: ZeroMQ packet sources and publisher, file replay pacing, Prometheus metrics and
# the HTTP endpoints. The numerics libraries never link what this one links.
staff_add_library(transport
  SOURCES CurveKeys.cpp Daemon.cpp DaemonCalibrations.cpp DaemonConfig.cpp EventFd.cpp MessageBuilder.cpp FileReplaySource.cpp HttpServer.cpp InputJournal.cpp Metrics.cpp Publisher.cpp ReplayOptions.cpp
          ReplayPacer.cpp Topics.cpp TopicSequencer.cpp ZapHandler.cpp ZmqPacketSource.cpp Log.cpp TextFormatLocation.cpp
  PUBLIC_DEPS staff::core staff::telemetry staff::pipeline staff::proto prometheus-cpp::core Threads::Threads
  PRIVATE_DEPS PkgConfig::LIBZMQ)
target_compile_definitions(staff_transport PRIVATE STAFF_VERSION="${PROJECT_VERSION}")
