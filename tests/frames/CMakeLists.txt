staff_add_test(frames_tests SOURCES FrameChainConfig_test.cpp FrameChain_test.cpp DEPS staff::frames LABELS frames)
