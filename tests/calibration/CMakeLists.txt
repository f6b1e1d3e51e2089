staff_add_test(calibration_tests
  SOURCES TransferFunction_test.cpp StreamingDeconvolver_test.cpp ReferenceCalibrator_test.cpp KernelDesign_test.cpp
          WelchPsd_test.cpp WindowFit_test.cpp FftWisdom_test.cpp SampleHistory_test.cpp
          OverlapSaveCorrelator_test.cpp BlockCorrelator_test.cpp WindowEmitter_test.cpp DeconvolverOptions_test.cpp SpanFit_test.cpp
          SpinToneTracker_test.cpp
  DEPS staff::calibration PkgConfig::FFTW3 LABELS calibration)
