// netCDF-4 (HDF5) writer of ArchiveFile through the netCDF-C library (Debian libnetcdf-dev).
#include <netcdf.h>

#include <map>
#include <stdexcept>

#include "core/Error.hpp"
#include "products/ArchiveFile.hpp"

namespace staff::products {
namespace {

nc_type ncType(ValueType t) {
  switch (t) {
    case ValueType::kInt64:
    case ValueType::kTt2000:
      return NC_INT64;
    case ValueType::kDouble:
      return NC_DOUBLE;
    case ValueType::kUInt32:
      return NC_UINT;
    case ValueType::kChar:
      return NC_CHAR;
  }
  return NC_NAT;
}

// One netCDF-4 file. Stores the ids of the file, its dimensions and variables, and each record
// variable's record count. Values go to HDF5 chunk by chunk (ProductSink hands chunk-sized
// appends), so that memory stays bounded by the chunk cache.
class NetcdfFile final : public ArchiveFile {
 public:
  NetcdfFile(const std::string& path, int deflateLevel) : path_(path), deflate_(deflateLevel) {
    STAFF_ASSERT(deflateLevel >= 0 && deflateLevel <= 9, "deflate level 0..9");
    check(nc_create(path.c_str(), NC_NETCDF4 | NC_CLOBBER, &ncid_), "create");
    open_ = true;
    int old = 0;
    check(nc_set_fill(ncid_, NC_NOFILL, &old), "set_fill");  // every value is written
  }
  ~NetcdfFile() override {
    if (open_) nc_close(ncid_);
  }

  void define(const std::vector<VariableSpec>& vars,
              const std::vector<Attribute>& globals) override {
    STAFF_ASSERT(vars_.empty(), "define once");
    std::map<std::string, int> dims;
    auto dim = [&](const std::string& name, std::size_t size) {
      auto it = dims.find(name);
      if (it != dims.end()) return it->second;
      int id = 0;
      check(nc_def_dim(ncid_, name.c_str(), size, &id), "def_dim " + name);
      dims[name] = id;
      return id;
    };
    for (const VariableSpec& v : vars) {
      Var var;
      var.spec = v;
      std::vector<int> ids;
      std::vector<std::size_t> chunk;
      if (!v.recordDim.empty()) {
        ids.push_back(dim(v.recordDim, NC_UNLIMITED));
        chunk.push_back(v.chunkRecords);
      }
      for (const Dim& d : v.dims) {
        ids.push_back(dim(d.name, d.size));
        chunk.push_back(d.size);
      }
      check(nc_def_var(ncid_, v.name.c_str(), ncType(v.type), static_cast<int>(ids.size()),
                       ids.data(), &var.id),
            "def_var " + v.name);
      if (!v.recordDim.empty()) {
        check(nc_def_var_chunking(ncid_, var.id, NC_CHUNKED, chunk.data()),
              "def_var_chunking " + v.name);
        if (deflate_ > 0)
          check(nc_def_var_deflate(ncid_, var.id, 1, 1, deflate_), "def_var_deflate " + v.name);
      }
      for (const Attribute& a : v.attributes) put(var.id, a);
      vars_.push_back(std::move(var));
    }
    for (const Attribute& a : globals) put(NC_GLOBAL, a);
    check(nc_enddef(ncid_), "enddef");
    // No chunk cache: every append but a file's last is whole chunks, which HDF5 then writes
    // straight from the caller's buffer instead of through a zero-filled cache buffer per chunk
    // (perf: about 15 % of `staff calibrate` to netCDF). Set after enddef: at definition netCDF
    // enlarges a variable's cache to hold one chunk.
    for (const Var& v : vars_)
      if (!v.spec.recordDim.empty())
        check(nc_set_var_chunk_cache(ncid_, v.id, 0, 0, 0.0f),
              "set_var_chunk_cache " + v.spec.name);
  }

  void append(std::size_t index, const void* values, std::size_t records) override {
    Var& v = vars_.at(index);
    if (records == 0) return;
    std::vector<std::size_t> start, count;
    if (!v.spec.recordDim.empty()) {
      start.push_back(v.records);
      count.push_back(records);
    } else {
      STAFF_ASSERT(records == 1 && v.records == 0, "a static variable is written once");
    }
    for (const Dim& d : v.spec.dims) {
      start.push_back(0);
      count.push_back(d.size);
    }
    check(nc_put_vara(ncid_, v.id, start.data(), count.data(), values), "put_vara " + v.spec.name);
    v.records += records;
  }

  void close(const std::vector<Attribute>& moreGlobals) override {
    if (!moreGlobals.empty()) {
      check(nc_redef(ncid_), "redef");
      for (const Attribute& a : moreGlobals) put(NC_GLOBAL, a);
      check(nc_enddef(ncid_), "enddef");
    }
    open_ = false;
    check(nc_close(ncid_), "close");
  }

 private:
  struct Var {
    VariableSpec spec;
    int id = 0;
    std::size_t records = 0;  // appended so far
  };

  void check(int status, const std::string& what) const {
    if (status != NC_NOERR)
      throw std::runtime_error(path_ + ": netCDF " + what + ": " + nc_strerror(status));
  }

  void put(int varid, const Attribute& a) {
    const AttrValue& v = a.value;
    const char* name = a.name.c_str();
    switch (v.type) {
      case ValueType::kChar:
        check(nc_put_att_text(ncid_, varid, name, v.text.size(), v.text.data()), a.name);
        break;
      case ValueType::kInt64:
      case ValueType::kTt2000:
        check(nc_put_att_longlong(ncid_, varid, name, NC_INT64, v.ints.size(),
                                  reinterpret_cast<const long long*>(v.ints.data())),
              a.name);
        break;
      case ValueType::kDouble:
        check(nc_put_att_double(ncid_, varid, name, NC_DOUBLE, v.doubles.size(), v.doubles.data()),
              a.name);
        break;
      case ValueType::kUInt32:
        check(nc_put_att_uint(ncid_, varid, name, NC_UINT, v.uints.size(), v.uints.data()), a.name);
        break;
    }
  }

  std::string path_;
  int deflate_;  // 0..9
  int ncid_ = 0;
  bool open_ = false;      // ncid_ is open
  std::vector<Var> vars_;  // in definition order
};

static_assert(sizeof(long long) == sizeof(std::int64_t));

}  // namespace

std::unique_ptr<ArchiveFile> openNetcdf(const std::string& path, int deflateLevel) {
  return std::make_unique<NetcdfFile>(path, deflateLevel);
}

}  // namespace staff::products
