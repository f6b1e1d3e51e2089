staff_add_test(telemetry_tests
  SOURCES PacketDecoder_test.cpp PacketEncoder_test.cpp StreamTracker_test.cpp RawFileReader_test.cpp RawInputCheck_test.cpp
          TelemetryFrontEnd_test.cpp
  DEPS staff::telemetry LABELS telemetry)
