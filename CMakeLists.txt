# STAFF-SC streaming calibration service: top-level build.
cmake_minimum_required(VERSION 3.25)
project(staff_sc VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(STAFF_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
set(STAFF_SANITIZE "" CACHE STRING "Comma-separated sanitizers, e.g. address,undefined or thread")
option(STAFF_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
# Sanitizers of a fuzz build: ASan + UBSan (the default, CI); "undefined" alone is about twice as
# fast for long runs (docs/reliability.md says which build each long run used).
set(STAFF_FUZZ_SANITIZERS "address,undefined" CACHE STRING "Sanitizers of a STAFF_FUZZ build")
option(STAFF_BENCH "Build the Google Benchmark programs (deploy/bench.sh turns it on)" OFF)
option(STAFF_TESTS "Build the tests" ON)

# Install layout (cmake --install, docs/deployment.md): GNUInstallDirs under CMAKE_INSTALL_PREFIX,
# and the configuration in /etc/staff for the system prefixes /usr and /usr/local (FHS: host
# configuration in /etc; the systemd unit reads it there), PREFIX/etc/staff for any other prefix.
include(GNUInstallDirs)
if(NOT DEFINED STAFF_INSTALL_CONFDIR)
  if(CMAKE_INSTALL_PREFIX STREQUAL "/usr" OR CMAKE_INSTALL_PREFIX STREQUAL "/usr/local")
    set(STAFF_INSTALL_CONFDIR /etc/staff)
  else()
    set(STAFF_INSTALL_CONFDIR ${CMAKE_INSTALL_PREFIX}/etc/staff)
  endif()
endif()

find_program(STAFF_CCACHE ccache)
if(STAFF_CCACHE)
  set(CMAKE_C_COMPILER_LAUNCHER ${STAFF_CCACHE})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${STAFF_CCACHE})
endif()

# Warnings for project code only (applied per target through staff_apply_warnings).
add_library(staff_warnings INTERFACE)
target_compile_options(staff_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
  -Wno-sign-conversion -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual)
if(STAFF_WERROR)
  target_compile_options(staff_warnings INTERFACE -Werror)
endif()

if(STAFF_SANITIZE)
  string(REPLACE "," ";" _san_list "${STAFF_SANITIZE}")
  list(JOIN _san_list "," _san_flag)
  add_compile_options(-fsanitize=${_san_flag} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${_san_flag})
endif()
if(STAFF_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "STAFF_FUZZ needs clang: configure with -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,${STAFF_FUZZ_SANITIZERS} -fno-omit-frame-pointer
                      -fsanitize-coverage-ignorelist=${PROJECT_SOURCE_DIR}/tests/fuzz/coverage-ignorelist.txt)
  add_link_options(-fsanitize=${STAFF_FUZZ_SANITIZERS})
  # A fuzz build holds the libraries and the fuzz targets only (tests/fuzz): no gtest programs, no
  # benchmarks, no services built with coverage instrumentation.
  set(STAFF_TESTS OFF)
  set(STAFF_BENCH OFF)
endif()

# All third-party packages are found here and nowhere else (Debian packages, see docs/dependencies.md).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
pkg_check_modules(ERFA REQUIRED IMPORTED_TARGET erfa)
pkg_check_modules(NETCDF REQUIRED IMPORTED_TARGET netcdf)  # product files (src/products)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)  # sd_notify of staffd (src/ops)
find_package(ZLIB REQUIRED)                                # GZIP of CDF product files
find_package(cppzmq REQUIRED)                              # ZeroMQ (its target libzmq) for staff_net
find_package(Protobuf REQUIRED)
find_package(prometheus-cpp CONFIG REQUIRED)
find_package(Threads REQUIRED)
if(STAFF_TESTS)
  find_package(GTest REQUIRED)
endif()
if(STAFF_BENCH)
  find_package(benchmark REQUIRED)
endif()
if(STAFF_FUZZ)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)  # writes the seed corpus
endif()

# staff_add_library(<stage> SOURCES ... DEPS ...): target staff_<stage>, alias staff::<stage>.
function(staff_add_library stage)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(staff_${stage} ${ARG_SOURCES})
  add_library(staff::${stage} ALIAS staff_${stage})
  target_include_directories(staff_${stage} PUBLIC ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(staff_${stage} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS} staff_warnings)
endfunction()

add_subdirectory(proto)
add_subdirectory(src)
if(NOT STAFF_FUZZ)
  add_subdirectory(services)
endif()
if(STAFF_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(STAFF_BENCH)
  add_subdirectory(tests/bench)
endif()
if(STAFF_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(NOT STAFF_FUZZ)
  include(cmake/Install.cmake)  # cmake --install: docs/deployment.md, "Install"
endif()
