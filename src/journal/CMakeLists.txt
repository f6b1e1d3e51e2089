# staff_journal: the input journal (rotating raw packet files and the publish checkpoint), the
# file replay source and its pacing.
staff_add_library(journal
  SOURCES InputJournal.cpp FileReplaySource.cpp ReplayPacer.cpp ReplayTimeIndex.cpp ReplayController.cpp
  PUBLIC_DEPS staff::core staff::telemetry staff::calibration staff::config staff::ops staff::net
              Threads::Threads)
