// A self-describing column file (netCDF-4 or CDF): variables along record dimensions, typed
// attributes, written incrementally. The two formats implement it; ProductSink fills it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <variant>
#include <vector>

namespace staff::products {

enum class ValueType {
  kInt64,   // netCDF NC_INT64, CDF CDF_INT8
  kTt2000,  // netCDF NC_INT64, CDF CDF_TIME_TT2000
  kDouble,  // NC_DOUBLE, CDF_REAL8
  kUInt32,  // NC_UINT, CDF_UINT4
  kChar,    // NC_CHAR, CDF_CHAR (the last dimension is the string length)
};
std::size_t valueSize(ValueType t);

// An attribute value: text, or numbers of one type (an attribute of a variable has its type where
// the conventions say so: _FillValue, FILLVAL, VALIDMIN/MAX, flag_masks).
struct AttrValue {
  ValueType type = ValueType::kChar;
  std::string text;                  // kChar
  std::vector<std::int64_t> ints;    // kInt64, kTt2000
  std::vector<double> doubles;       // kDouble
  std::vector<std::uint32_t> uints;  // kUInt32

  static AttrValue str(std::string s);
  static AttrValue f64(std::vector<double> v);
  static AttrValue i64(std::vector<std::int64_t> v);
  static AttrValue tt2000(std::vector<std::int64_t> v);
  static AttrValue u32(std::vector<std::uint32_t> v);
  std::size_t count() const;  // elements (characters for text)
  friend bool operator==(const AttrValue&, const AttrValue&) = default;
};

struct Attribute {
  std::string name;
  AttrValue value;
};

struct Dim {
  std::string name;
  std::size_t size = 0;
};

struct VariableSpec {
  std::string name;
  ValueType type = ValueType::kDouble;
  // The record dimension ("time", "dc_time", ...): records are appended along it. Empty: a static
  // variable, written once with append(var, values, 1) (netCDF: no record dimension; CDF: not
  // record-varying, one record).
  std::string recordDim;
  std::vector<Dim> dims;              // the dimensions of one record, outermost first
  std::vector<Attribute> attributes;  // in order
  std::size_t chunkRecords = 16384;   // records per chunk (netCDF chunk, CDF compressed block)

  std::size_t valuesPerRecord() const;  // product of dims
  std::size_t recordBytes() const { return valuesPerRecord() * valueSize(type); }
};

class ArchiveFile {
 public:
  virtual ~ArchiveFile() = default;
  // Declares the variables (their index in `vars` is their id for append) and the global
  // attributes known before the data. Once, before any append.
  virtual void define(const std::vector<VariableSpec>& vars,
                      const std::vector<Attribute>& globals) = 0;
  // Appends `records` records to variable `var`, values in row-major order (native byte order).
  virtual void append(std::size_t var, const void* values, std::size_t records) = 0;
  // Adds global attributes known only after the data (a run summary) and completes the file.
  virtual void close(const std::vector<Attribute>& moreGlobals) = 0;
};

// Compression of every record variable: 0 = none, 1..9 = deflate (netCDF, with the shuffle filter)
// or GZIP (CDF) at that level.
std::unique_ptr<ArchiveFile> openNetcdf(const std::string& path, int deflateLevel);
std::unique_ptr<ArchiveFile> openCdf(const std::string& path, int gzipLevel);

}  // namespace staff::products
