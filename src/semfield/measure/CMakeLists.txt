semfield_add_module(measure
  SOURCES height_profile.cpp height_map.cpp
  DEPS semfield_core semfield_io semfield_acquisition semfield_geometry fmt::fmt OpenMP::OpenMP_CXX)
