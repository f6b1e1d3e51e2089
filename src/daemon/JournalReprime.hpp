// A restart's re-prime of one spacecraft's output from the journal (docs/journal.md), as a small
// state machine: which regenerated messages are suppressed, which are re-numbered, when it ends.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "daemon/MessageBuilder.hpp"

namespace staff::transport {

// The journal's packets re-run through the pipeline regenerate the messages of the run so far,
// numbered by a scratch sequencer. The first `alreadyPublished` deterministic ones were published
// before the restart and are suppressed; later ones are re-numbered with the run's own sequence
// numbers; once the position reaches `alreadyPublished` the builder numbers from the run's
// sequencer directly.
//   kPriming --position reaches alreadyPublished (caughtUp())--> kLive
//   kPriming --the journal's end comes first (journalEnd())-----> kAbandoned: publish nothing more
// A worker with nothing to re-prime (a new run, a replay) starts in kLive.
// Stores the position and counts only (a few words). Not thread-safe: the worker's own.
class JournalReprime {
 public:
  enum class State : std::uint8_t { kPriming, kLive, kAbandoned };
  // What to do with one message the builder produced.
  enum class Verdict : std::uint8_t {
    kSuppress,  // published before the restart
    kRestamp,   // new, but numbered by the scratch sequencer: give it the run's next sequence
    kPublish,   // as it is
    kDrop,      // kAbandoned: nothing more is published
  };

  explicit JournalReprime(std::uint64_t alreadyPublished);

  // Counts the message (when deterministic) and says what to do with it.
  Verdict next(const OutgoingMessage& m);
  // After a batch of messages: true once, when the re-prime has just caught up (kPriming ->
  // kLive); the caller then numbers from the run's sequencer.
  bool caughtUp();
  // The end of the journal's items: when the re-run came up short of what was published, the
  // state becomes kAbandoned and the reason is returned.
  std::optional<std::string> journalEnd(int spacecraft);

  State state() const { return state_; }
  bool priming() const { return state_ == State::kPriming; }
  // Deterministic messages of this spacecraft produced in this run (PublishTag::position).
  std::uint64_t position() const { return position_; }
  std::uint64_t suppressed() const { return suppressed_; }
  std::uint64_t alreadyPublished() const { return alreadyPublished_; }

 private:
  std::uint64_t alreadyPublished_;  // deterministic messages published before the restart
  std::uint64_t position_ = 0;      // deterministic messages produced so far
  std::uint64_t suppressed_ = 0;    // of those, suppressed
  State state_;
};

}  // namespace staff::transport
