// Attribute values and variable sizes shared by the netCDF and CDF writers.
#include "products/ArchiveFile.hpp"

#include "core/Error.hpp"

namespace staff::products {

std::size_t valueSize(ValueType t) {
  switch (t) {
    case ValueType::kInt64:
    case ValueType::kTt2000:
    case ValueType::kDouble:
      return 8;
    case ValueType::kUInt32:
      return 4;
    case ValueType::kChar:
      return 1;
  }
  return 0;
}

AttrValue AttrValue::str(std::string s) {
  AttrValue v;
  v.type = ValueType::kChar;
  v.text = std::move(s);
  return v;
}
AttrValue AttrValue::f64(std::vector<double> d) {
  AttrValue v;
  v.type = ValueType::kDouble;
  v.doubles = std::move(d);
  return v;
}
AttrValue AttrValue::i64(std::vector<std::int64_t> i) {
  AttrValue v;
  v.type = ValueType::kInt64;
  v.ints = std::move(i);
  return v;
}
AttrValue AttrValue::tt2000(std::vector<std::int64_t> i) {
  AttrValue v = i64(std::move(i));
  v.type = ValueType::kTt2000;
  return v;
}
AttrValue AttrValue::u32(std::vector<std::uint32_t> u) {
  AttrValue v;
  v.type = ValueType::kUInt32;
  v.uints = std::move(u);
  return v;
}

std::size_t AttrValue::count() const {
  switch (type) {
    case ValueType::kChar:
      return text.size();
    case ValueType::kInt64:
    case ValueType::kTt2000:
      return ints.size();
    case ValueType::kDouble:
      return doubles.size();
    case ValueType::kUInt32:
      return uints.size();
  }
  return 0;
}

std::size_t VariableSpec::valuesPerRecord() const {
  std::size_t n = 1;
  for (const Dim& d : dims) n *= d.size;
  STAFF_ASSERT(n > 0, "a variable dimension of size 0");
  return n;
}

}  // namespace staff::products
