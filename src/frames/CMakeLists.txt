# staff_frames: rotation chain SCS -> ... -> SR2 -> GSE, spin phase from sun pulses, attitude,
# GEI J2000 -> GSE (docs/frames.md). Numerics only, no I/O; depends on staff::core alone.
staff_add_library(frames
  SOURCES AttitudeHistory.cpp FrameChain.cpp FrameChainConfig.cpp GeiToGse.cpp
          GeiToGseInterpolator.cpp SpinPhaseModel.cpp Sr2ToGse.cpp
  PUBLIC_DEPS staff::core
  PRIVATE_DEPS PkgConfig::ERFA)
if(STAFF_FUZZ)
  # As for staff_calibration: rotations and interpolation, no comparison tracing (edge coverage stays).
  target_compile_options(staff_frames PRIVATE -fno-sanitize-coverage=trace-cmp)
endif()
