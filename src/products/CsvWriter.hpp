// Buffered CSV output with exact number formatting (shortest round-trip for doubles).
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace staff::products {

class CsvWriter {
 public:
  explicit CsvWriter(std::FILE* out);
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

  CsvWriter& field(std::int64_t v);
  CsvWriter& field(std::uint64_t v);
  CsvWriter& field(int v) { return field(static_cast<std::int64_t>(v)); }
  CsvWriter& field(unsigned v) { return field(static_cast<std::uint64_t>(v)); }
  CsvWriter& field(double v);  // shortest text that reads back to the same double
  CsvWriter& field(std::string_view v);
  void endRow();
  void raw(std::string_view text);
  bool flush();  // false when the output failed (e.g. a closed pipe)

 private:
  void separator();
  std::FILE* out_;
  std::string buf_;  // pending output
  bool rowStarted_ = false;
};

}  // namespace staff::products
