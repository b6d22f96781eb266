semfield_add_test(acquisition_test SOURCES vendor_metadata_test.cpp tiff_file_test.cpp
                  import_test.cpp ${PROJECT_SOURCE_DIR}/tests/io/sample_dataset.cpp)
target_include_directories(acquisition_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/io)
