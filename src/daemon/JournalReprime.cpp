// A restart's re-prime from the journal (JournalReprime.hpp).
#include "daemon/JournalReprime.hpp"

namespace staff::transport {

JournalReprime::JournalReprime(std::uint64_t alreadyPublished)
    : alreadyPublished_(alreadyPublished),
      state_(alreadyPublished > 0 ? State::kPriming : State::kLive) {}

JournalReprime::Verdict JournalReprime::next(const OutgoingMessage& m) {
  if (state_ == State::kAbandoned) return Verdict::kDrop;
  if (m.deterministic) ++position_;
  if (state_ == State::kLive) return Verdict::kPublish;
  if (m.deterministic && position_ <= alreadyPublished_) {
    ++suppressed_;
    return Verdict::kSuppress;
  }
  return Verdict::kRestamp;
}

bool JournalReprime::caughtUp() {
  if (state_ != State::kPriming || position_ < alreadyPublished_) return false;
  state_ = State::kLive;
  return true;
}

std::optional<std::string> JournalReprime::journalEnd(int spacecraft) {
  if (state_ != State::kPriming || position_ >= alreadyPublished_) return std::nullopt;
  state_ = State::kAbandoned;
  return "sc" + std::to_string(spacecraft) + ": the journal re-run produced " +
         std::to_string(position_) + " of the " + std::to_string(alreadyPublished_) +
         " messages already published";
}

}  // namespace staff::transport
