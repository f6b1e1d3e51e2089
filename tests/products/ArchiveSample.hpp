// A sample product for the archive writers' tests: variables of every type (record and static,
// scalar, vector and matrix records), attributes of every type, appended in uneven pieces; and its
// canonical text as CdfReadBack.java prints a CDF file (doubles as their bits), so that the text
// jcdf reads back can be compared with what was written, bit for bit.
#pragma once

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "products/ArchiveFile.hpp"

namespace staff::products::test {

struct SampleVariable {
  VariableSpec spec;
  std::vector<unsigned char> data;  // every record, row-major, host order
  std::size_t records = 0;
};

struct ArchiveSample {
  std::vector<SampleVariable> vars;
  std::vector<Attribute> globals, summary;
};

// `records` records of the time-like variables; fixed seed.
inline ArchiveSample makeArchiveSample(std::size_t records, std::size_t chunk) {
  ArchiveSample s;
  std::mt19937_64 rng(20161231);
  std::uniform_real_distribution<double> u(-1e3, 1e3);
  auto var = [&](VariableSpec spec, std::size_t n) {
    spec.chunkRecords = chunk;
    SampleVariable v;
    v.spec = std::move(spec);
    v.records = n;
    v.data.resize(n * v.spec.recordBytes());
    s.vars.push_back(std::move(v));
    return &s.vars.back();
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Dim three{"component", 3};
  {
    auto* v = var({"time_tt2000",
                   ValueType::kTt2000,
                   "time",
                   {},
                   {{"VAR_TYPE", AttrValue::str("support_data")},
                    {"FILLVAL", AttrValue::tt2000({std::numeric_limits<std::int64_t>::min()})}}},
                  records);
    std::vector<std::int64_t> t(records);
    for (std::size_t i = 0; i < records; ++i)
      t[i] = 536500866000000000LL + static_cast<std::int64_t>(i) * 2222222;
    std::memcpy(v->data.data(), t.data(), v->data.size());
  }
  {
    auto* v = var({"time",
                   ValueType::kInt64,
                   "time",
                   {},
                   {{"units", AttrValue::str("nanoseconds since 1970-01-01 00:00:00")}}},
                  records);
    std::vector<std::int64_t> t(records);
    for (std::size_t i = 0; i < records; ++i)
      t[i] = 1483228797000000000LL + static_cast<std::int64_t>(i) * 2222222;
    std::memcpy(v->data.data(), t.data(), v->data.size());
  }
  {
    auto* v = var({"b",
                   ValueType::kDouble,
                   "time",
                   {three},
                   {{"units", AttrValue::str("nT")},
                    {"_FillValue", AttrValue::f64({nan})},
                    {"VALIDMIN", AttrValue::f64({-1e5})},
                    {"FILLVAL", AttrValue::f64({-1e31})},
                    {"DEPEND_0", AttrValue::str("time_tt2000")}}},
                  records);
    std::vector<double> b(3 * records);
    for (std::size_t i = 0; i < b.size(); ++i) b[i] = u(rng);
    b[4] = nan;
    b[5] = -0.0;
    b[7] = std::numeric_limits<double>::denorm_min();
    b[8] = std::numeric_limits<double>::infinity();
    std::memcpy(v->data.data(), b.data(), v->data.size());
  }
  {
    auto* v = var({"quality",
                   ValueType::kUInt32,
                   "time",
                   {},
                   {{"flag_masks", AttrValue::u32({1, 2, 4, 0x80000000u})},
                    {"flag_meanings", AttrValue::str("a b c d")}}},
                  records);
    std::vector<std::uint32_t> q(records);
    for (std::size_t i = 0; i < records; ++i) q[i] = static_cast<std::uint32_t>(rng());
    q[0] = 0xFFFFFFFFu;
    std::memcpy(v->data.data(), q.data(), v->data.size());
  }
  {
    auto* v = var({"psd",
                   ValueType::kDouble,
                   "spectrum_time",
                   {Dim{"frequency", 5}, three},
                   {{"DEPEND_0", AttrValue::str("spectrum_time_tt2000")}}},
                  7);
    std::vector<double> p(7 * 15);
    for (double& x : p) x = std::exp(u(rng) / 100.0);
    std::memcpy(v->data.data(), p.data(), v->data.size());
  }
  {
    auto* v = var({"label",
                   ValueType::kChar,
                   "",
                   {three, Dim{"label_length", 4}},
                   {{"VAR_TYPE", AttrValue::str("metadata")}}},
                  1);
    const char labels[] = "Bx\0\0By\0\0Bz\0\0";
    std::memcpy(v->data.data(), labels, 12);
  }
  s.globals = {{"Conventions", AttrValue::str("CF-1.10")},
               {"title", AttrValue::str("a sample with \"quotes\", a tab\tand UTF-8 \xc3\xa9")},
               {"numbers", AttrValue::f64({1.0 / 3.0, -2.5e-300})},
               {"count", AttrValue::i64({-7, 9007199254740993LL})},
               {"when", AttrValue::tt2000({536500868184000000LL})}};
  s.summary = {{"samples", AttrValue::i64({static_cast<std::int64_t>(records)})},
               {"rates_present", AttrValue::str("hbr")}};
  return s;
}

// Writes the sample through `file` in pieces of 1, 7, then `piece` records (a static variable
// once).
inline void writeArchiveSample(const ArchiveSample& s, ArchiveFile& file, std::size_t piece) {
  std::vector<VariableSpec> specs;
  for (const auto& v : s.vars) specs.push_back(v.spec);
  file.define(specs, s.globals);
  for (std::size_t k = 0; k < s.vars.size(); ++k) {
    const SampleVariable& v = s.vars[k];
    const std::size_t rb = v.spec.recordBytes();
    std::size_t done = 0;
    for (std::size_t step : {std::size_t{1}, std::size_t{7}}) {
      if (v.spec.recordDim.empty() || done + step > v.records) break;
      file.append(k, v.data.data() + done * rb, step);
      done += step;
    }
    while (done < v.records) {
      const std::size_t n = std::min(piece, v.records - done);
      file.append(k, v.data.data() + done * rb, n);
      done += n;
    }
  }
  file.close(s.summary);
}

inline const char* jcdfTypeName(ValueType t) {
  switch (t) {
    case ValueType::kInt64:
      return "INT8";
    case ValueType::kTt2000:
      return "TIME_TT2000";
    case ValueType::kDouble:
      return "REAL8";
    case ValueType::kUInt32:
      return "UINT4";
    case ValueType::kChar:
      return "CHAR";
  }
  return "?";
}

inline std::string quoted(const std::string& text) {
  std::string out = "\"";
  for (const unsigned char c : text) {
    if (c < 0x20 || c >= 0x7f || c == '"' || c == '\\') {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    } else {
      out += static_cast<char>(c);
    }
  }
  return out + "\"";
}

inline std::string bits(double d) {
  std::uint64_t u = 0;
  std::memcpy(&u, &d, 8);
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016" PRIx64, u);
  return buf;
}

inline std::string attrText(const AttrValue& v) {
  std::string out = jcdfTypeName(v.type);
  out += ' ';
  std::string items;
  auto sep = [&] {
    if (!items.empty()) items += ' ';
  };
  switch (v.type) {
    case ValueType::kChar:
      items = quoted(v.text);
      break;
    case ValueType::kDouble:
      for (double d : v.doubles) {
        sep();
        items += bits(d);
      }
      break;
    case ValueType::kUInt32:
      for (auto x : v.uints) {
        sep();
        items += std::to_string(x);
      }
      break;
    default:
      for (auto x : v.ints) {
        sep();
        items += std::to_string(x);
      }
      break;
  }
  return out + items;
}

// One record of a variable as CdfReadBack.java prints it.
inline std::string recordText(const SampleVariable& v, std::size_t r) {
  const std::size_t n = v.spec.valuesPerRecord();
  const unsigned char* p = v.data.data() + r * v.spec.recordBytes();
  std::string out;
  auto sep = [&] {
    if (!out.empty()) out += ' ';
  };
  if (v.spec.type == ValueType::kChar) {
    const std::size_t len = v.spec.dims.back().size;
    for (std::size_t i = 0; i < n / len; ++i) {
      sep();
      out += quoted(std::string(reinterpret_cast<const char*>(p) + i * len, len));
    }
    return out;
  }
  for (std::size_t i = 0; i < n; ++i) {
    sep();
    switch (v.spec.type) {
      case ValueType::kDouble: {
        double d;
        std::memcpy(&d, p + 8 * i, 8);
        out += bits(d);
        break;
      }
      case ValueType::kUInt32: {
        std::uint32_t x;
        std::memcpy(&x, p + 4 * i, 4);
        out += std::to_string(x);
        break;
      }
      default: {
        std::int64_t x;
        std::memcpy(&x, p + 8 * i, 8);
        out += std::to_string(x);
        break;
      }
    }
  }
  return out;
}

// The text CdfReadBack.java prints for the CDF file of this sample: global attributes, then per
// variable its attributes in attribute-number order (the CDF writer numbers the variable
// attributes in the order of their first use) and its records.
inline std::string expectedCdfText(const ArchiveSample& s) {
  std::string out;
  for (const auto& a : s.globals) out += "global " + a.name + ": " + attrText(a.value) + "\n";
  for (const auto& a : s.summary) out += "global " + a.name + ": " + attrText(a.value) + "\n";
  std::vector<std::string> order;
  for (const auto& v : s.vars)
    for (const auto& a : v.spec.attributes)
      if (a.name[0] != '_' && std::find(order.begin(), order.end(), a.name) == order.end())
        order.push_back(a.name);
  for (const auto& v : s.vars) {
    std::vector<std::size_t> dims;
    for (const Dim& d : v.spec.dims) dims.push_back(d.size);
    if (v.spec.type == ValueType::kChar) dims.pop_back();
    std::string d;
    for (std::size_t i = 0; i < dims.size(); ++i) d += (i ? "," : "") + std::to_string(dims[i]);
    out += "variable " + v.spec.name + ": " + jcdfTypeName(v.spec.type) + " dims [" + d +
           "] records " + std::to_string(v.records) + (v.spec.recordDim.empty() ? " novary" : "") +
           "\n";
    for (const std::string& name : order)
      for (const auto& a : v.spec.attributes)
        if (a.name == name) out += "  attribute " + a.name + ": " + attrText(a.value) + "\n";
    for (std::size_t r = 0; r < v.records; ++r)
      out += "  record " + std::to_string(r) + ": " + recordText(v, r) + "\n";
  }
  return out;
}

}  // namespace staff::products::test
