semfield_add_module(eval
  SOURCES bse_metrics.cpp surface_metrics.cpp
  DEPS semfield_core semfield_physics nanoflann::nanoflann OpenMP::OpenMP_CXX)
