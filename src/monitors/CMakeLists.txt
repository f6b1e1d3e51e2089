# staff_monitors: the science monitors' numerics (docs/science-monitors.md): spectral matrix, SVD
# polarisation (paper 8.2), STAFF-FGM cross-calibration (paper 9), noise floor (paper 4). Numerics
# only, no I/O beyond reading the sensitivity table; no Protobuf, ZeroMQ or Prometheus.
staff_add_library(monitors
  SOURCES CrossCalibration.cpp FgmToSr2.cpp NoiseFloorMonitor.cpp SensitivityCurve.cpp
          SpectralMatrix.cpp SvdPolarisation.cpp WaveformComparison.cpp WindowedStatistics.cpp
  PUBLIC_DEPS staff::core staff::calibration staff::frames Eigen3::Eigen)
# staff_monitor_stage: the monitors on a spacecraft pipeline's inputs and outputs (MonitorStage),
# for `staff monitors` and the end-to-end tests; apart so that staff_monitors keeps its numerics-only
# dependencies.
staff_add_library(monitor_stage
  SOURCES MonitorStage.cpp
  PUBLIC_DEPS staff::monitors staff::pipeline staff::telemetry)
