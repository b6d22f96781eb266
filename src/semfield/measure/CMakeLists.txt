semfield_add_module(measure
  SOURCES height_profile.cpp
  DEPS semfield_core semfield_geometry OpenMP::OpenMP_CXX)
