// CDF 3 writer of ArchiveFile, written by hand from the CDF Internal Format Description (NASA GSFC
// SPDF, version 3.x; docs/dependencies.md says why): the subset these files need, single-file,
// row-major, zVariables only, IBMPC (little-endian) data encoding, each variable uncompressed or
// GZIP-compressed. Record layouts (IFD chapter 2; every integer field big-endian):
//   magic      0xCDF30001 0x0000FFFF (version 3, file not compressed as a whole)
//   CDR   (1)  GDRoffset, Version, Release, Encoding, Flags (bit 0 row major, bit 1 single file),
//              rfuA, rfuB, Increment, Identifier, rfuE, Copyright[256]                     312
//              octets
//   GDR   (2)  rVDRhead, zVDRhead, ADRhead, eof, NrVars, NumAttr, rMaxRec, rNumDims, NzVars,
//              UIRhead, rfuC, LeapSecondLastUpdated, rfuE (rDimSizes: none)                  84
//              octets
//   ADR   (4)  ADRnext, AgrEDRhead, Scope, Num, NgrEntries, MAXgrEntry, rfuA, AzEDRhead, NzEntries,
//              MAXzEntry, rfuE, Name[256]                                                  324
//              octets
//   AgrEDR (5) / AzEDR (9)  AEDRnext, AttrNum, DataType, Num, NumElems, NumStrings, rfuB, rfuC,
//              rfuD, rfuE, Value (in the data encoding)                              56 + value
//              octets
//   zVDR  (8)  VDRnext, DataType, MaxRec, VXRhead, VXRtail, Flags (bit 0 record variance, bit 2
//              compression), SRecords, rfuB, rfuC, rfuF, NumElems, Num, CPRorSPRoffset,
//              BlockingFactor, Name[256], zNumDims, zDimSizes[], DimVarys[]         344 + 8
//              zNumDims
//   VXR   (6)  VXRnext, Nentries, NusedEntries, First[N], Last[N], Offset[N]          28 + 16 N
//   octets VVR   (7)  the records                                                              12 +
//   data CPR  (11)  cType (5 = GZIP), rfuA, pCount (1), cParms[1] (the level)                  28
//   octets CVVR (13)  rfuA, CSize, the records in gzip format                                 24 +
//   CSize
// Every record starts with RecordSize (8 octets, the whole record) and RecordType (4). The data
// records are appended as they come (one VVR or CVVR per append); the descriptors (CPR, VXR, zVDR,
// ADR, AEDR) follow them at close, and then the GDR's pointers and the file size are patched in.
#include <zlib.h>

#include <bit>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <stdexcept>

#include "core/Error.hpp"
#include "products/ArchiveFile.hpp"

namespace staff::products {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the CDF writer writes host order as IBMPC encoding");

// Record types and constants (IFD 2; data types and encodings as in the CDF library's cdf.h).
constexpr std::int32_t kCdr = 1, kGdr = 2, kAdr = 4, kAgrEdr = 5, kVxr = 6, kVvr = 7, kZvdr = 8,
                       kAzEdr = 9, kCpr = 11, kCvvr = 13;
constexpr std::int32_t kCdfInt8 = 8, kCdfUint4 = 14, kCdfReal8 = 22, kCdfTt2000 = 33, kCdfChar = 51;
constexpr std::int32_t kIbmpcEncoding = 6;
constexpr std::int32_t kGzipCompression = 5;
constexpr std::int32_t kGlobalScope = 1, kVariableScope = 2;
constexpr std::int64_t kCdrOffset = 8, kCdrSize = 312, kGdrOffset = kCdrOffset + kCdrSize,
                       kGdrSize = 84;
constexpr std::int64_t kAdrSize = 324, kAedrHeaderSize = 56, kCprSize = 28;
constexpr std::size_t kNameLength = 256;
constexpr int kVxrEntries = 256;  // entries per VXR of a variable's chain
constexpr std::int32_t kLeapSecondLastUpdated =
    20170101;  // last leap second of the TT2000 table used (ERFA)

std::int32_t cdfType(ValueType t) {
  switch (t) {
    case ValueType::kInt64:
      return kCdfInt8;
    case ValueType::kTt2000:
      return kCdfTt2000;
    case ValueType::kDouble:
      return kCdfReal8;
    case ValueType::kUInt32:
      return kCdfUint4;
    case ValueType::kChar:
      return kCdfChar;
  }
  return 0;
}

// Big-endian fields of an internal record, built in memory and written in one piece.
class Fields {
 public:
  Fields& i32(std::int32_t v) { return be(static_cast<std::uint32_t>(v), 4); }
  Fields& i64(std::int64_t v) { return be(static_cast<std::uint64_t>(v), 8); }
  Fields& name(const std::string& s) {
    STAFF_ASSERT(s.size() < kNameLength, "CDF names are at most 255 characters");
    bytes_.append(s);
    bytes_.append(kNameLength - s.size(), '\0');
    return *this;
  }
  Fields& raw(const void* p, std::size_t n) {
    bytes_.append(static_cast<const char*>(p), n);
    return *this;
  }
  // Starts a record: RecordSize (the whole record) and RecordType.
  static Fields record(std::int64_t size, std::int32_t type) {
    Fields f;
    f.i64(size).i32(type);
    return f;
  }
  const std::string& bytes() const { return bytes_; }

 private:
  Fields& be(std::uint64_t v, int n) {
    for (int i = n - 1; i >= 0; --i) bytes_ += static_cast<char>((v >> (8 * i)) & 0xFF);
    return *this;
  }
  std::string bytes_;
};

// The value of an attribute entry in the data encoding (little-endian), and its CDF type and count.
std::string entryValue(const AttrValue& v) {
  switch (v.type) {
    case ValueType::kChar:
      return v.text;
    case ValueType::kInt64:
    case ValueType::kTt2000:
      return {reinterpret_cast<const char*>(v.ints.data()), v.ints.size() * 8};
    case ValueType::kDouble:
      return {reinterpret_cast<const char*>(v.doubles.data()), v.doubles.size() * 8};
    case ValueType::kUInt32:
      return {reinterpret_cast<const char*>(v.uints.data()), v.uints.size() * 4};
  }
  return {};
}

// One CDF file. Stores the open FILE, the variables with the index of their data records
// (first/last record, file offset of each VVR/CVVR), the global attributes, and the offset of the
// end of the file. Memory: 16 octets per appended block, plus one block's compressed copy.
class CdfFile final : public ArchiveFile {
 public:
  CdfFile(const std::string& path, int gzipLevel)
      : path_(path), level_(gzipLevel), file_(nullptr, std::fclose) {
    STAFF_ASSERT(gzipLevel >= 0 && gzipLevel <= 9, "gzip level 0..9");
    file_.reset(std::fopen(path.c_str(), "wb"));
    if (!file_) fail("cannot create the file");
    std::setvbuf(file_.get(), nullptr, _IOFBF, 1 << 20);
    // Magic numbers, then room for the CDR and the GDR, written at close.
    Fields magic;
    magic.i32(static_cast<std::int32_t>(0xCDF30001u)).i32(0x0000FFFF);
    write(magic.bytes());
    write(std::string(static_cast<std::size_t>(kCdrSize + kGdrSize), '\0'));
  }

  void define(const std::vector<VariableSpec>& vars,
              const std::vector<Attribute>& globals) override {
    STAFF_ASSERT(vars_.empty(), "define once");
    for (const VariableSpec& s : vars) {
      Var v;
      v.spec = s;
      v.dims.reserve(s.dims.size());
      for (const Dim& d : s.dims) v.dims.push_back(static_cast<std::int32_t>(d.size));
      if (s.type == ValueType::kChar) {  // the last dimension is the string length: NumElems
        STAFF_ASSERT(!v.dims.empty(),
                     "a CDF_CHAR variable needs its string length as last dimension");
        v.numElems = v.dims.back();
        v.dims.pop_back();
      }
      v.compressed = level_ > 0 && !s.recordDim.empty();
      vars_.push_back(std::move(v));
    }
    globals_ = globals;
  }

  void append(std::size_t index, const void* values, std::size_t records) override {
    Var& v = vars_.at(index);
    if (records == 0) return;
    STAFF_ASSERT(!v.spec.recordDim.empty() || (records == 1 && v.records == 0),
                 "a static variable is written once");
    STAFF_ASSERT(v.records + records <= 0x7FFFFFFFu, "CDF record numbers are 32-bit");
    const std::size_t bytes = records * v.spec.recordBytes();
    const std::int64_t offset = end_;
    if (v.compressed) {
      compress(values, bytes);
      Fields f = Fields::record(24 + static_cast<std::int64_t>(gz_.size()), kCvvr);
      f.i32(0).i64(static_cast<std::int64_t>(gz_.size()));
      write(f.bytes());
      write(gz_.data(), gz_.size());
    } else {
      write(Fields::record(12 + static_cast<std::int64_t>(bytes), kVvr).bytes());
      write(values, bytes);
    }
    v.entries.push_back({static_cast<std::int32_t>(v.records),
                         static_cast<std::int32_t>(v.records + records - 1), offset});
    v.records += records;
  }

  void close(const std::vector<Attribute>& moreGlobals) override {
    for (const Attribute& a : moreGlobals) globals_.push_back(a);
    writeIndexes();
    const std::int64_t zvdrHead = writeVariableDescriptors();
    const std::vector<Attr> attrs = collectAttributes();
    const std::int64_t adrHead = writeAttributes(attrs);
    writeFileDescriptors(zvdrHead, adrHead, attrs.size());
    std::FILE* f = file_.release();
    if (std::fclose(f) != 0) fail("close");
  }

 private:
  // Attributes: the global ones first, then each variable attribute name once (CDF attribute
  // names are one namespace), its entries one per variable that has it.
  struct Entry {
    std::int32_t num = 0;  // gEntry number, or the zVariable number
    const AttrValue* value = nullptr;
  };
  struct Attr {
    std::string name;
    std::int32_t scope = kGlobalScope;
    std::vector<Entry> entries;
  };

  // Per variable: CPR, the VXR chain, then the zVDRs (linked) after all of them.
  void writeIndexes() {
    for (Var& v : vars_) {
      if (v.compressed) {
        v.cpr = end_;
        Fields f = Fields::record(kCprSize, kCpr);
        f.i32(kGzipCompression).i32(0).i32(1).i32(level_);
        write(f.bytes());
      }
      for (std::size_t i = 0; i < v.entries.size(); i += kVxrEntries) {
        const std::size_t n = std::min<std::size_t>(kVxrEntries, v.entries.size() - i);
        const std::int64_t size = 28 + 16 * static_cast<std::int64_t>(n);
        const bool last = i + n == v.entries.size();
        if (v.vxrHead == 0) v.vxrHead = end_;
        v.vxrTail = end_;
        Fields f = Fields::record(size, kVxr);
        f.i64(last ? 0 : end_ + size)
            .i32(static_cast<std::int32_t>(n))
            .i32(static_cast<std::int32_t>(n));
        for (std::size_t j = i; j < i + n; ++j) f.i32(v.entries[j].first);
        for (std::size_t j = i; j < i + n; ++j) f.i32(v.entries[j].last);
        for (std::size_t j = i; j < i + n; ++j) f.i64(v.entries[j].offset);
        write(f.bytes());
      }
    }
  }

  // The zVDRs, linked; returns the offset of the first (0 without variables).
  std::int64_t writeVariableDescriptors() {
    const std::int64_t zvdrHead = vars_.empty() ? 0 : end_;
    for (std::size_t k = 0; k < vars_.size(); ++k) {
      const Var& v = vars_[k];
      const auto nd = static_cast<std::int64_t>(v.dims.size());
      const std::int64_t size = 344 + 8 * nd;
      const bool recordVarying = !v.spec.recordDim.empty();
      std::int32_t flags = recordVarying ? 1 : 0;
      if (v.compressed) flags |= 4;
      Fields f = Fields::record(size, kZvdr);
      f.i64(k + 1 < vars_.size() ? end_ + size : 0)
          .i32(cdfType(v.spec.type))
          .i32(static_cast<std::int32_t>(v.records) - 1)
          .i64(v.vxrHead)
          .i64(v.vxrTail)
          .i32(flags)
          .i32(0)   // SRecords: no sparse records
          .i32(0)   // rfuB
          .i32(-1)  // rfuC
          .i32(-1)  // rfuF
          .i32(v.numElems)
          .i32(static_cast<std::int32_t>(k))
          .i64(v.compressed ? v.cpr : -1)
          .i32(v.compressed ? static_cast<std::int32_t>(v.spec.chunkRecords) : 0)
          .name(v.spec.name)
          .i32(static_cast<std::int32_t>(nd));
      for (std::int32_t d : v.dims) f.i32(d);
      for (std::size_t d = 0; d < v.dims.size(); ++d) f.i32(-1);  // DimVarys: VARY
      write(f.bytes());
    }
    return zvdrHead;
  }

  std::vector<Attr> collectAttributes() const {
    std::vector<Attr> attrs;
    std::map<std::string, std::size_t> byName;
    for (const Attribute& a : globals_) {
      STAFF_ASSERT(!byName.count(a.name), "a global attribute given twice");
      byName[a.name] = attrs.size();
      attrs.push_back({a.name, kGlobalScope, {{0, &a.value}}});
    }
    for (std::size_t k = 0; k < vars_.size(); ++k) {
      for (const Attribute& a : vars_[k].spec.attributes) {
        if (!a.name.empty() && a.name[0] == '_') continue;  // netCDF-only (_FillValue)
        auto it = byName.find(a.name);
        if (it == byName.end()) {
          it = byName.emplace(a.name, attrs.size()).first;
          attrs.push_back({a.name, kVariableScope, {}});
        }
        STAFF_ASSERT(attrs[it->second].scope == kVariableScope,
                     "an attribute name used globally and per variable");
        attrs[it->second].entries.push_back({static_cast<std::int32_t>(k), &a.value});
      }
    }
    return attrs;
  }

  // The ADRs, each followed by its AEDRs; returns the offset of the first ADR.
  std::int64_t writeAttributes(const std::vector<Attr>& attrs) {
    const std::int64_t adrHead = attrs.empty() ? 0 : end_;
    for (std::size_t i = 0; i < attrs.size(); ++i) {
      const Attr& a = attrs[i];
      std::vector<std::string> values;
      std::int64_t entriesSize = 0;
      for (const Entry& e : a.entries) {
        values.push_back(entryValue(*e.value));
        STAFF_ASSERT(e.value->count() > 0, "an empty attribute value");
        entriesSize += kAedrHeaderSize + static_cast<std::int64_t>(values.back().size());
      }
      const bool global = a.scope == kGlobalScope;
      const std::int64_t first = a.entries.empty() ? 0 : end_ + kAdrSize;
      const std::int32_t n = static_cast<std::int32_t>(a.entries.size());
      const std::int32_t maxNum = a.entries.empty() ? -1 : a.entries.back().num;
      Fields f = Fields::record(kAdrSize, kAdr);
      f.i64(i + 1 < attrs.size() ? end_ + kAdrSize + entriesSize : 0)
          .i64(global ? first : 0)
          .i32(a.scope)
          .i32(static_cast<std::int32_t>(i))
          .i32(global ? n : 0)
          .i32(global ? maxNum : -1)
          .i32(0)
          .i64(global ? 0 : first)
          .i32(global ? 0 : n)
          .i32(global ? -1 : maxNum)
          .i32(-1)
          .name(a.name);
      write(f.bytes());
      for (std::size_t j = 0; j < a.entries.size(); ++j) {
        const std::int64_t size = kAedrHeaderSize + static_cast<std::int64_t>(values[j].size());
        const AttrValue& v = *a.entries[j].value;
        Fields e = Fields::record(size, global ? kAgrEdr : kAzEdr);
        e.i64(j + 1 < a.entries.size() ? end_ + size : 0)
            .i32(static_cast<std::int32_t>(i))
            .i32(cdfType(v.type))
            .i32(a.entries[j].num)
            .i32(static_cast<std::int32_t>(v.count()))
            .i32(0)   // NumStrings: one string (0 as the library writes for a plain string)
            .i32(0)   // rfuB
            .i32(0)   // rfuC
            .i32(-1)  // rfuD
            .i32(-1)  // rfuE
            .raw(values[j].data(), values[j].size());
        write(e.bytes());
      }
    }
    return adrHead;
  }

  // The CDR and GDR at the start of the file, now that every offset is known.
  void writeFileDescriptors(std::int64_t zvdrHead, std::int64_t adrHead, std::size_t nAttrs) {
    Fields cdr = Fields::record(kCdrSize, kCdr);
    std::string copyright =
        "Common Data Format (CDF)\nwritten by STAFF-SC staff_products from the CDF Internal "
        "Format Description\n";
    copyright.resize(256, '\0');
    cdr.i64(kGdrOffset)
        .i32(3)
        .i32(9)
        .i32(kIbmpcEncoding)
        .i32(3 /* row major, single file */)
        .i32(0)
        .i32(0)
        .i32(0)
        .i32(-1)
        .i32(-1)
        .raw(copyright.data(), copyright.size());
    Fields gdr = Fields::record(kGdrSize, kGdr);
    gdr.i64(0)
        .i64(zvdrHead)
        .i64(adrHead)
        .i64(end_)
        .i32(0)  // NrVars
        .i32(static_cast<std::int32_t>(nAttrs))
        .i32(-1)  // rMaxRec
        .i32(0)   // rNumDims
        .i32(static_cast<std::int32_t>(vars_.size()))
        .i64(0)  // UIRhead
        .i32(0)  // rfuC
        .i32(kLeapSecondLastUpdated)
        .i32(-1);  // rfuE
    STAFF_ASSERT(static_cast<std::int64_t>(cdr.bytes().size()) == kCdrSize &&
                     static_cast<std::int64_t>(gdr.bytes().size()) == kGdrSize,
                 "CDR/GDR sizes");
    if (std::fseek(file_.get(), kCdrOffset, SEEK_SET) != 0) fail("seek");
    if (std::fwrite(cdr.bytes().data(), 1, cdr.bytes().size(), file_.get()) != cdr.bytes().size() ||
        std::fwrite(gdr.bytes().data(), 1, gdr.bytes().size(), file_.get()) != gdr.bytes().size())
      fail("write");
  }

  struct IndexEntry {
    std::int32_t first = 0, last = 0;  // record numbers
    std::int64_t offset = 0;           // of the VVR or CVVR
  };
  struct Var {
    VariableSpec spec;
    std::vector<std::int32_t> dims;  // zDimSizes (without a CDF_CHAR's string length)
    std::int32_t numElems = 1;       // string length for CDF_CHAR
    bool compressed = false;
    std::size_t records = 0;
    std::vector<IndexEntry> entries;  // one per VVR/CVVR, in record order
    std::int64_t cpr = 0, vxrHead = 0, vxrTail = 0;
  };

  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error(path_ + ": CDF " + what + ": " + std::strerror(errno));
  }
  void write(const void* p, std::size_t n) {
    if (std::fwrite(p, 1, n, file_.get()) != n) fail("write");
    end_ += static_cast<std::int64_t>(n);
  }
  void write(const std::string& s) { write(s.data(), s.size()); }

  // gzip format (RFC 1952) of `n` octets into gz_ (zlib: windowBits 15 + 16 writes the gzip
  // wrapper).
  void compress(const void* p, std::size_t n) {
    z_stream zs{};
    if (deflateInit2(&zs, level_, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK)
      throw std::runtime_error(path_ + ": zlib deflateInit2 failed");
    gz_.resize(deflateBound(&zs, static_cast<uLong>(n)));
    zs.next_in = static_cast<Bytef*>(const_cast<void*>(p));
    zs.avail_in = static_cast<uInt>(n);
    zs.next_out = gz_.data();
    zs.avail_out = static_cast<uInt>(gz_.size());
    const int rc = deflate(&zs, Z_FINISH);
    gz_.resize(gz_.size() - zs.avail_out);
    deflateEnd(&zs);
    if (rc != Z_STREAM_END) throw std::runtime_error(path_ + ": zlib deflate failed");
  }

  std::string path_;
  int level_;                                             // 0: uncompressed
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file_;  // open until close()
  std::int64_t end_ = 0;                                  // octets written (file offset of the end)
  std::vector<Var> vars_;
  std::vector<Attribute> globals_;
  std::vector<Bytef> gz_;  // the last block compressed
};

}  // namespace

std::unique_ptr<ArchiveFile> openCdf(const std::string& path, int gzipLevel) {
  return std::make_unique<CdfFile>(path, gzipLevel);
}

}  // namespace staff::products
