# staff_ops: metrics (and a real Prometheus scraping them when /usr/bin/prometheus exists), the HTTP
# server, logging.
staff_add_test(ops_tests SOURCES Metrics_test.cpp Prometheus_test.cpp Log_test.cpp HttpServer_test.cpp
  DEPS staff::ops staff_test_support LABELS ops)
