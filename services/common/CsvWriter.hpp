// The buffered CSV writer of the command-line tools lives in staff_products
// (products/CsvWriter.hpp).
#pragma once

#include "products/CsvWriter.hpp"

namespace staff::cli {
using products::CsvWriter;
}  // namespace staff::cli
