# staff_core: time, units, frame-tagged vectors, errors, quality flags. No I/O.
staff_add_library(core
  SOURCES Error.cpp JsonString.cpp QualityFlags.cpp Sha256.cpp Time.cpp
  PUBLIC_DEPS Eigen3::Eigen
  PRIVATE_DEPS PkgConfig::ERFA)
