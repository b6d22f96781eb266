semfield_add_module(field
  SOURCES parameter_store.cpp adam.cpp parameter_file.cpp sdf_field.cpp
  DEPS semfield_core OpenMP::OpenMP_CXX Eigen3::Eigen)
# The optimiser's square roots vectorise only when they need not set errno (IEEE results
# are unchanged; nothing reads errno).
set_source_files_properties(adam.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)
