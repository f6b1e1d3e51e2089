// Buffered CSV output.
#include "products/CsvWriter.hpp"

#include <charconv>
#include <cmath>

namespace staff::products {

CsvWriter::CsvWriter(std::FILE* out) : out_(out) {
  buf_.reserve(1 << 16);
}
CsvWriter::~CsvWriter() {
  flush();
}

void CsvWriter::separator() {
  if (rowStarted_) buf_ += ',';
  rowStarted_ = true;
}

CsvWriter& CsvWriter::field(std::int64_t v) {
  separator();
  char tmp[24];
  auto r = std::to_chars(tmp, tmp + sizeof tmp, v);
  buf_.append(tmp, r.ptr);
  return *this;
}

CsvWriter& CsvWriter::field(std::uint64_t v) {
  separator();
  char tmp[24];
  auto r = std::to_chars(tmp, tmp + sizeof tmp, v);
  buf_.append(tmp, r.ptr);
  return *this;
}

CsvWriter& CsvWriter::field(double v) {
  separator();
  if (std::isnan(v)) {
    buf_ += "nan";
    return *this;
  }
  char tmp[32];
  auto r = std::to_chars(tmp, tmp + sizeof tmp, v);
  buf_.append(tmp, r.ptr);
  return *this;
}

CsvWriter& CsvWriter::field(std::string_view v) {
  separator();
  buf_.append(v);
  return *this;
}

void CsvWriter::endRow() {
  buf_ += '\n';
  rowStarted_ = false;
  if (buf_.size() > (1 << 16) - 256) flush();
}

void CsvWriter::raw(std::string_view text) {
  buf_.append(text);
}

bool CsvWriter::flush() {
  if (buf_.empty()) return std::ferror(out_) == 0;
  const std::size_t n = std::fwrite(buf_.data(), 1, buf_.size(), out_);
  const bool ok = n == buf_.size();
  buf_.clear();
  return ok && std::fflush(out_) == 0;
}

}  // namespace staff::products
