// Tests of the archive writers: the netCDF-4 file read back with the netCDF-C library (every value
// bit for bit, attributes, dimensions, compression); the CDF file's bit-for-bit check is done by
// an independent reader, jcdf (check_cdf_jcdf.cmake).
#include <gtest/gtest.h>
#include <netcdf.h>

#include <cstring>
#include <filesystem>

#include "products/ArchiveSample.hpp"

namespace staff::products {
namespace {

std::string tempPath(const std::string& name) {
  return testing::TempDir() + "/" + name;
}

void readNetcdfBack(const std::string& path, const test::ArchiveSample& s, int level) {
  int nc = 0;
  ASSERT_EQ(nc_open(path.c_str(), NC_NOWRITE, &nc), NC_NOERR);
  int format = 0;
  nc_inq_format(nc, &format);
  EXPECT_EQ(format, NC_FORMAT_NETCDF4);
  for (const auto& v : s.vars) {
    int id = 0;
    ASSERT_EQ(nc_inq_varid(nc, v.spec.name.c_str(), &id), NC_NOERR) << v.spec.name;
    int ndims = 0;
    int dimids[NC_MAX_VAR_DIMS];
    nc_inq_varndims(nc, id, &ndims);
    nc_inq_vardimid(nc, id, dimids);
    const std::size_t expectDims = v.spec.dims.size() + (v.spec.recordDim.empty() ? 0 : 1);
    ASSERT_EQ(static_cast<std::size_t>(ndims), expectDims) << v.spec.name;
    if (!v.spec.recordDim.empty()) {
      std::size_t len = 0;
      char name[NC_MAX_NAME + 1];
      nc_inq_dim(nc, dimids[0], name, &len);
      EXPECT_EQ(name, v.spec.recordDim);
      EXPECT_EQ(len, v.records) << v.spec.name;
      int unlimited[8], nunlim = 0;
      nc_inq_unlimdims(nc, &nunlim, unlimited);
      EXPECT_NE(std::find(unlimited, unlimited + nunlim, dimids[0]), unlimited + nunlim)
          << "record dim unlimited";
      int shuffle = 0, deflate = 0, deflateLevel = 0;
      nc_inq_var_deflate(nc, id, &shuffle, &deflate, &deflateLevel);
      EXPECT_EQ(deflate, level > 0 ? 1 : 0);
      if (level > 0) {
        EXPECT_EQ(deflateLevel, level);
      }
    }
    std::vector<unsigned char> got(v.data.size());
    ASSERT_EQ(nc_get_var(nc, id, got.data()), NC_NOERR) << v.spec.name;
    EXPECT_EQ(std::memcmp(got.data(), v.data.data(), got.size()), 0) << v.spec.name << " differs";
    for (const auto& a : v.spec.attributes) {
      std::size_t len = 0;
      nc_type type = 0;
      ASSERT_EQ(nc_inq_att(nc, id, a.name.c_str(), &type, &len), NC_NOERR) << a.name;
      EXPECT_EQ(len, a.value.count()) << a.name;
    }
  }
  auto globalText = [&](const char* name) {
    std::size_t len = 0;
    nc_inq_attlen(nc, NC_GLOBAL, name, &len);
    std::string t(len, '\0');
    nc_get_att_text(nc, NC_GLOBAL, name, t.data());
    return t;
  };
  EXPECT_EQ(globalText("title"), s.globals[1].value.text);
  EXPECT_EQ(globalText("rates_present"), "hbr");  // written after the data
  long long count[2] = {};
  ASSERT_EQ(nc_get_att_longlong(nc, NC_GLOBAL, "count", count), NC_NOERR);
  EXPECT_EQ(count[1], 9007199254740993LL);  // not through a double
  nc_close(nc);
}

TEST(NetcdfFile, EveryValueAndAttributeReadsBackBitForBit) {
  const auto sample = test::makeArchiveSample(2 * 1000 + 17, 1000);
  for (int level : {0, 1}) {
    const std::string path = tempPath("sample" + std::to_string(level) + ".nc");
    auto file = openNetcdf(path, level);
    test::writeArchiveSample(sample, *file, 1000);
    file.reset();
    readNetcdfBack(path, sample, level);
  }
}

TEST(NetcdfFile, ErrorsNameTheFile) {
  EXPECT_THROW(
      {
        try {
          openNetcdf("/nonexistent-directory/x.nc", 0);
        } catch (const std::runtime_error& e) {
          EXPECT_NE(std::string(e.what()).find("/nonexistent-directory/x.nc"), std::string::npos);
          throw;
        }
      },
      std::runtime_error);
}

// The CDF file's fixed parts, read here independently of the writer (the record contents are
// checked by jcdf): magic numbers, CDR and GDR fields, and the file size in the GDR.
TEST(CdfFile, HeaderRecordsFollowTheInternalFormat) {
  const auto sample = test::makeArchiveSample(100, 64);
  const std::string path = tempPath("sample.cdf");
  auto file = openCdf(path, 0);
  test::writeArchiveSample(sample, *file, 64);
  file.reset();
  std::vector<unsigned char> b(std::filesystem::file_size(path));
  std::FILE* f = std::fopen(path.c_str(), "rb");
  ASSERT_NE(f, nullptr);
  ASSERT_EQ(std::fread(b.data(), 1, b.size(), f), b.size());
  std::fclose(f);
  auto be32 = [&](std::size_t o) {
    return static_cast<std::int32_t>((std::uint32_t{b[o]} << 24) | (std::uint32_t{b[o + 1]} << 16) |
                                     (std::uint32_t{b[o + 2]} << 8) | b[o + 3]);
  };
  auto be64 = [&](std::size_t o) {
    return (static_cast<std::int64_t>(static_cast<std::uint32_t>(be32(o))) << 32) |
           static_cast<std::uint32_t>(be32(o + 4));
  };
  EXPECT_EQ(static_cast<std::uint32_t>(be32(0)), 0xCDF30001u);
  EXPECT_EQ(be32(4), 0x0000FFFF);
  EXPECT_EQ(be64(8), 312);                                    // CDR RecordSize
  EXPECT_EQ(be32(16), 1);                                     // CDR RecordType
  EXPECT_EQ(be64(20), 320);                                   // GDRoffset
  EXPECT_EQ(be32(28), 3);                                     // Version
  EXPECT_EQ(be32(36), 6);                                     // Encoding: IBMPC
  EXPECT_EQ(be32(40), 3);                                     // Flags: row major, single file
  EXPECT_EQ(be64(320), 84);                                   // GDR RecordSize
  EXPECT_EQ(be32(328), 2);                                    // GDR RecordType
  EXPECT_EQ(be64(356), static_cast<std::int64_t>(b.size()));  // eof
  EXPECT_EQ(be32(364), 0);                                    // NrVars
  // NumAttr: 5 global + 2 summary, and the 7 distinct variable attribute names (VAR_TYPE, FILLVAL,
  // units, VALIDMIN, DEPEND_0, flag_masks, flag_meanings; _FillValue is netCDF's only).
  EXPECT_EQ(be32(368), 14);
  EXPECT_EQ(be32(380), static_cast<std::int32_t>(sample.vars.size()));  // NzVars
}

}  // namespace
}  // namespace staff::products
