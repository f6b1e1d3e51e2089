staff_add_test(frames_tests SOURCES FrameChainConfig_test.cpp FrameChain_test.cpp GeiToGse_test.cpp Sr2ToGse_test.cpp AttitudeHistory_test.cpp SpinPhaseModel_test.cpp
          GeiToGseInterpolator_test.cpp FramesEndToEnd_test.cpp
  DEPS staff::frames PkgConfig::ERFA LABELS frames)

# staff frames: output format (three lines of three numbers) and a bad-time rejection.
set(_num "[-]?[0-9][0-9.]*(e[-+][0-9]+)?")
set(_row "${_num} ${_num} ${_num}\n")
add_test(NAME frames_cli_gei2gse COMMAND staff frames gei2gse --time 2004-08-12T11:00:00Z)
set_tests_properties(frames_cli_gei2gse PROPERTIES LABELS frames
  PASS_REGULAR_EXPRESSION "^${_row}${_row}${_row}$")
add_test(NAME frames_cli_sr2_axes
  COMMAND staff frames sr2-axes --time 2004-08-12T11:00:00Z --ra 90 --dec -66.56)
set_tests_properties(frames_cli_sr2_axes PROPERTIES LABELS frames
  PASS_REGULAR_EXPRESSION "^0.99999[0-9.e-]* ${_num} ${_num}\n${_num} -0.99999[0-9.e-]* ${_num}\n${_num} ${_num} -0.99999[0-9.e-]*\n$")
add_test(NAME frames_cli_bad_time COMMAND staff frames gei2gse --time 2004-13-12T11:00:00Z)
set_tests_properties(frames_cli_bad_time PROPERTIES LABELS frames WILL_FAIL TRUE)
