# staff_monitors: the science monitors' numerics (docs/science-monitors.md): spectral matrix, SVD
# polarisation (paper 8.2), STAFF-FGM cross-calibration (paper 9), noise floor (paper 4). Numerics
# only, no I/O beyond reading the sensitivity table; no Protobuf, ZeroMQ or Prometheus.
staff_add_library(monitors
  SOURCES CrossCalibration.cpp FgmToSr2.cpp NoiseFloorMonitor.cpp SensitivityCurve.cpp
          SpectralMatrix.cpp SvdPolarisation.cpp WaveformComparison.cpp WindowedStatistics.cpp
  PUBLIC_DEPS staff::core staff::calibration staff::frames Eigen3::Eigen)
