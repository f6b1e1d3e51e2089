staff_add_test(pipeline_tests SOURCES SpacecraftPipeline_test.cpp GseHighPass_test.cpp SpectraAccumulator_test.cpp DEPS staff::pipeline LABELS pipeline)
