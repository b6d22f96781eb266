semfield_add_test(field_test
  SOURCES field_gradient_test.cpp field_model_test.cpp adam_test.cpp parameter_file_test.cpp)
