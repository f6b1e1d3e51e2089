// Writes the archive sample (ArchiveSample.hpp) as CDF, uncompressed and GZIP, and the text that
// CdfReadBack.java must print for them, for the jcdf test (check_cdf_jcdf.cmake).
//   usage: products_write_archive_sample OUTDIR
#include <cstdio>
#include <fstream>
#include <string>

#include "products/ArchiveSample.hpp"

int main(int argc, char** argv) {
  using namespace staff::products;
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUTDIR\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  // 3 chunks and a part of records for the time variables; more than 256 blocks (a VXR chain).
  const auto sample = test::makeArchiveSample(2 * 4096 + 1000, 4096);
  const auto many = test::makeArchiveSample(3000, 64);
  for (const auto& [name, s, level, piece] : {std::tuple{"plain", &sample, 0, std::size_t{4096}},
                                              std::tuple{"gzip", &sample, 6, std::size_t{4096}},
                                              std::tuple{"chain", &many, 1, std::size_t{10}}}) {
    auto file = openCdf(dir + "/" + name + ".cdf", level);
    test::writeArchiveSample(*s, *file, piece);
    std::ofstream(dir + "/" + name + ".expected.txt") << test::expectedCdfText(*s);
  }
  return 0;
}
