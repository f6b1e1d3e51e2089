# staff_products: the batch science products of `staff calibrate`: netCDF-4 (libnetcdf) and CDF
# (written here from the CDF Internal Format Description, GZIP by zlib) files, CSV, and the
# metadata that makes them self-describing. Depends on the numerics only, never on staff_transport.
staff_add_library(products
  SOURCES ArchiveFile.cpp CdfFile.cpp CsvWriter.cpp NetcdfFile.cpp ProductSchema.cpp ProductSink.cpp
  PUBLIC_DEPS staff::core staff::calibration staff::pipeline
  PRIVATE_DEPS PkgConfig::NETCDF ZLIB::ZLIB)
