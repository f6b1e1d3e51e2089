# staff_ops: what an operator sees of the daemon: Prometheus metrics, the poll(2) HTTP server of
# /metrics /healthz /readyz, logging, the eventfd wake-up the daemon's threads share, and systemd
# notifications (sd_notify, libsystemd).
staff_add_library(ops
  SOURCES Metrics.cpp HttpServer.cpp Log.cpp EventFd.cpp SystemdNotify.cpp
  PUBLIC_DEPS staff::core staff::telemetry staff::config prometheus-cpp::core Threads::Threads
  PRIVATE_DEPS PkgConfig::SYSTEMD)
target_compile_definitions(staff_ops PRIVATE STAFF_VERSION="${PROJECT_VERSION}")
