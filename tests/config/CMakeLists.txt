# staff_config: topic names, Z85 key text (the configuration reads key files without libzmq), the
# calibration ids (DaemonCalibrations_test.cpp).
staff_add_test(config_tests SOURCES Topics_test.cpp CurveServerConfig_test.cpp CalibrationOverrides_test.cpp ControlConfig_test.cpp
  DaemonCalibrations_test.cpp
  DEPS staff::config staff_test_support LABELS config)

# The generated Python modules import (the quicklook's view of the schema), with Debian's python3
# and python3-protobuf (the protoc and runtime versions match; a pyenv python may lack protobuf).
find_program(STAFF_DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(STAFF_DEBIAN_PYTHON3)
  add_test(NAME config_python_proto_import
           COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${PROJECT_BINARY_DIR}/python ${STAFF_DEBIAN_PYTHON3} -c
                   "from staff.v1 import messages_pb2, config_pb2; m = messages_pb2.Status(); m.header.sequence = 3; assert messages_pb2.Status.FromString(m.SerializeToString()).header.sequence == 3")
  set_tests_properties(config_python_proto_import PROPERTIES LABELS config)
endif()
