staff_add_test(calibration_tests
  SOURCES TransferFunction_test.cpp StreamingDeconvolver_test.cpp ReferenceCalibrator_test.cpp
          WelchPsd_test.cpp WindowFit_test.cpp FftWisdom_test.cpp
  DEPS staff::calibration PkgConfig::FFTW3 LABELS calibration)
