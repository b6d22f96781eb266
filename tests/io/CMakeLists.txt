semfield_add_test(io_test SOURCES npy_test.cpp dataset_test.cpp manifest_test.cpp image_test.cpp
                  output_folder_test.cpp sample_dataset.cpp)
semfield_add_test(mesh_io_test SOURCES mesh_io_test.cpp)
