# staff_calibration: transfer functions, kernel design, spin fit, reference calibrator, streaming
# deconvolver. No I/O beyond reading/writing transfer-function tables; no sockets.
staff_add_library(calibration
  SOURCES CalibrationParams.cpp Calibration.cpp Fft.cpp InstrumentModel.cpp KernelDesign.cpp
          KernelResponse.cpp LeastSquaresKernel.cpp ReferenceCalibrator.cpp SpinToneTracker.cpp StreamingDeconvolver.cpp SampleHistory.cpp
          OverlapSaveCorrelator.cpp BlockCorrelator.cpp WindowEmitter.cpp WindowValues.cpp SpanFit.cpp DeconvolverOptions.cpp TransferFunction.cpp TransferFunctionSet.cpp
          WelchPsd.cpp Window.cpp WindowFit.cpp
  PUBLIC_DEPS staff::core
  PRIVATE_DEPS PkgConfig::FFTW3)
if(STAFF_FUZZ)
  # Numerics whose comparisons are loop bounds and window positions, not decisions on the input:
  # comparison tracing (trace-cmp) taught the ingest fuzzer nothing here and was about 60 % of its
  # time. Edge coverage, ASan and UBSan stay on (docs/reliability.md).
  target_compile_options(staff_calibration PRIVATE -fno-sanitize-coverage=trace-cmp)
endif()
