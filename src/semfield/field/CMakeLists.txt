semfield_add_module(field
  SOURCES parameter_store.cpp adam.cpp parameter_file.cpp sdf_field.cpp
  DEPS semfield_core OpenMP::OpenMP_CXX Eigen3::Eigen)
