// Where a field of a text-format Protobuf file was written: for configuration errors with
// file:line:column (staffd's configuration, `staff sim` scenarios).
#pragma once

#include <google/protobuf/text_format.h>

#include <string>
#include <utility>
#include <vector>

namespace staff::transport {

// path: field names from the root message `root`, each with an index for repeated fields (-1
// otherwise). Returns the 1-based line and column of the deepest part of the path that was
// written in the file, or {0, 0} when not even the first part was.
std::pair<int, int> textFormatLocation(const google::protobuf::Descriptor* root,
                                       const google::protobuf::TextFormat::ParseInfoTree* tree,
                                       const std::vector<std::pair<std::string, int>>& path);

}  // namespace staff::transport
