semfield_add_test(pipeline_test SOURCES reconstruct_test.cpp result_folder_test.cpp depth_drift_test.cpp
                  ../io/sample_dataset.cpp)
target_include_directories(pipeline_test PRIVATE "${PROJECT_SOURCE_DIR}/tests/io")
semfield_add_test(settings_test SOURCES settings_test.cpp)
target_compile_definitions(settings_test PRIVATE SEMFIELD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
