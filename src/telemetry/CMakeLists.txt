# staff_telemetry: CCSDS packets, CRC, DWP decompression, stream continuity, raw packet files, encoder.
staff_add_library(telemetry
  SOURCES ApidMap.cpp Crc16.cpp PacketDecoder.cpp PacketEncoder.cpp Packets.cpp RawFileReader.cpp
          RawInputCheck.cpp StreamTracker.cpp TelemetryFrontEnd.cpp
  PUBLIC_DEPS staff::core)
if(STAFF_FUZZ)
  # The CRC is branch-free table arithmetic: coverage feedback learns nothing from it, and its
  # instrumented loop was the largest cost of the framing fuzz targets. ASan and UBSan stay on.
  # (Without coverage the build-wide -fsanitize-coverage-ignorelist is unused here: no warning.)
  set_source_files_properties(Crc16.cpp PROPERTIES COMPILE_OPTIONS
                              "-fno-sanitize=fuzzer-no-link;-Wno-unused-command-line-argument")
endif()
