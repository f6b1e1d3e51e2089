# staff_simulation: the forward model of `staff sim` (scenario -> field -> frames -> instrument ->
# ADC -> delta encoder -> CCSDS packets, and the truth). Numerics only: no protobuf, no I/O.
staff_add_library(simulation
  SOURCES FieldModel.cpp PacketAssembler.cpp ResponseFilter.cpp ScenarioSpec.cpp StreamSimulator.cpp
          SunPulseTrain.cpp
  PUBLIC_DEPS staff::telemetry staff::calibration staff::frames)
