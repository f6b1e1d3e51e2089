# staff_pipeline: per-spacecraft composition of telemetry, calibration and frames. No I/O.
staff_add_library(pipeline
  SOURCES SpacecraftPipeline.cpp GseHighPass.cpp DcCadence.cpp SpectraAccumulator.cpp
  PUBLIC_DEPS staff::telemetry staff::calibration staff::frames)
