# staff_telemetry: CCSDS packets, CRC, DWP decompression, stream continuity, raw packet files, encoder.
staff_add_library(telemetry
  SOURCES ApidMap.cpp Crc16.cpp PacketDecoder.cpp PacketEncoder.cpp Packets.cpp RawFileReader.cpp
          StreamTracker.cpp TelemetryFrontEnd.cpp
  PUBLIC_DEPS staff::core)
