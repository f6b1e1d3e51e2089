staff_add_test(frames_tests SOURCES FrameChainConfig_test.cpp FrameChain_test.cpp GeiToGse_test.cpp Sr2ToGse_test.cpp AttitudeHistory_test.cpp SpinPhaseModel_test.cpp
          GeiToGseInterpolator_test.cpp FramesEndToEnd_test.cpp
  DEPS staff::frames PkgConfig::ERFA LABELS frames)
