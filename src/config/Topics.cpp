// Topic names.
#include "config/Topics.hpp"

namespace staff::transport {
namespace {
constexpr std::string_view kSuffixes[] = {"wf.sr2", "wf.gse", "dc.sr2", "spectra.sr2",
                                          "event",  "xcal",   "waves",  "noise"};
}

std::string spacecraftTopic(int spacecraft, std::string_view suffix) {
  return "staff.sc" + std::to_string(spacecraft) + "." + std::string(suffix);
}

std::vector<std::string> standardTopics(int maxSpacecraft) {
  std::vector<std::string> out;
  for (int sc = 1; sc <= maxSpacecraft; ++sc)
    for (auto s : kSuffixes) out.push_back(spacecraftTopic(sc, s));
  out.emplace_back(kStatusTopic);
  return out;
}

std::vector<std::string> defaultRetainedTopics(int maxSpacecraft) {
  std::vector<std::string> out{std::string(kStatusTopic)};
  for (int sc = 1; sc <= maxSpacecraft; ++sc) out.push_back(spacecraftTopic(sc, "dc.sr2"));
  return out;
}

TopicKind topicKind(std::string_view topic) {
  if (topic == kStatusTopic) return TopicKind::kStatus;
  if (topicSpacecraft(topic) == 0) return TopicKind::kUnknown;
  const auto dot = topic.find('.', 8);  // after "staff.sc"
  const std::string_view suffix = topic.substr(dot + 1);
  if (suffix == "wf.sr2") return TopicKind::kWaveformSr2;
  if (suffix == "wf.gse") return TopicKind::kWaveformGse;
  if (suffix == "dc.sr2") return TopicKind::kDcSr2;
  if (suffix == "spectra.sr2") return TopicKind::kSpectraSr2;
  if (suffix == "event") return TopicKind::kEvent;
  if (suffix == "xcal") return TopicKind::kXcal;
  if (suffix == "waves") return TopicKind::kWaves;
  if (suffix == "noise") return TopicKind::kNoise;
  return TopicKind::kUnknown;
}

int topicSpacecraft(std::string_view topic) {
  constexpr std::string_view prefix = "staff.sc";
  if (!topic.starts_with(prefix)) return 0;
  std::size_t i = prefix.size();
  int sc = 0;
  while (i < topic.size() && topic[i] >= '0' && topic[i] <= '9' && sc < 1000)
    sc = sc * 10 + (topic[i++] - '0');
  if (i == prefix.size() || i >= topic.size() || topic[i] != '.') return 0;
  return sc;
}

}  // namespace staff::transport
