semfield_add_test(pipeline_test SOURCES reconstruct_test.cpp)
semfield_add_test(settings_test SOURCES settings_test.cpp)
target_compile_definitions(settings_test PRIVATE SEMFIELD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
