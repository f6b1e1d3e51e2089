# staff_proto: C++ code generated from proto/staff/v1/*.proto (headers as "staff/v1/messages.pb.h"),
# and the Python modules (build/python/staff/v1/*_pb2.py) for the quicklook tools.
# protoc writes paths relative to this directory (the import root), so this file lives in proto/.
set(STAFF_PROTOS staff/v1/config.proto staff/v1/messages.proto staff/v1/scenario.proto
                staff/v1/control.proto)

set(STAFF_PROTO_CPP_DIR ${CMAKE_CURRENT_BINARY_DIR}/cpp)
file(MAKE_DIRECTORY ${STAFF_PROTO_CPP_DIR})
add_library(staff_proto STATIC ${STAFF_PROTOS})
add_library(staff::proto ALIAS staff_proto)
protobuf_generate(TARGET staff_proto LANGUAGE cpp IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${STAFF_PROTO_CPP_DIR})
# Generated code is not ours: no staff_warnings, and SYSTEM so its headers do not trip -Werror in
# the targets that include them.
target_include_directories(staff_proto SYSTEM PUBLIC ${STAFF_PROTO_CPP_DIR})
target_link_libraries(staff_proto PUBLIC protobuf::libprotobuf)
set_target_properties(staff_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)

set(STAFF_PROTO_PYTHON_DIR ${PROJECT_BINARY_DIR}/python)
file(MAKE_DIRECTORY ${STAFF_PROTO_PYTHON_DIR})
protobuf_generate(LANGUAGE python OUT_VAR STAFF_PROTO_PY PROTOS ${STAFF_PROTOS}
                  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR} PROTOC_OUT_DIR ${STAFF_PROTO_PYTHON_DIR})
add_custom_target(staff_proto_python ALL DEPENDS ${STAFF_PROTO_PY}
                  COMMENT "Python modules from proto/staff/v1 in ${STAFF_PROTO_PYTHON_DIR}")
