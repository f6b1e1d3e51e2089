#include "config/TextFormatLocation.hpp"

#include <algorithm>

namespace staff::transport {

namespace pb = google::protobuf;

std::pair<int, int> textFormatLocation(const pb::Descriptor* root,
                                       const pb::TextFormat::ParseInfoTree* tree,
                                       const std::vector<std::pair<std::string, int>>& path) {
  int line = 0, column = 0;
  const pb::Descriptor* d = root;
  const pb::TextFormat::ParseInfoTree* t = tree;
  for (const auto& [name, index] : path) {
    if (!d || !t) break;
    const pb::FieldDescriptor* fd = d->FindFieldByName(name);
    if (!fd) break;
    const int i = fd->is_repeated() ? std::max(index, 0) : -1;
    const auto loc = t->GetLocation(fd, i);
    if (loc.line < 0) break;
    line = loc.line + 1;
    column = loc.column + 1;
    if (fd->type() != pb::FieldDescriptor::TYPE_MESSAGE) break;
    t = t->GetTreeForNested(fd, i);
    d = fd->message_type();
  }
  return {line, column};
}

}  // namespace staff::transport
