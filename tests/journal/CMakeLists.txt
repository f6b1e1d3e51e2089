# staff_journal: the input journal, the file replay source, replay pacing.
staff_add_test(journal_tests SOURCES InputJournal_test.cpp FileReplaySource_test.cpp ReplayPacer_test.cpp
  ReplayTimeIndex_test.cpp ReplayController_test.cpp
  DEPS staff::journal staff_test_support LABELS journal)
