# staff_calibration: transfer functions, kernel design, spin fit, reference calibrator, streaming
# deconvolver. No I/O beyond reading/writing transfer-function tables; no sockets.
staff_add_library(calibration
  SOURCES CalibrationParams.cpp Calibration.cpp Fft.cpp InstrumentModel.cpp KernelDesign.cpp
          ReferenceCalibrator.cpp StreamingDeconvolver.cpp TransferFunction.cpp TransferFunctionSet.cpp
          WelchPsd.cpp Window.cpp WindowFit.cpp
  PUBLIC_DEPS staff::core
  PRIVATE_DEPS PkgConfig::FFTW3)
