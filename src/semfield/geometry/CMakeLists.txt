semfield_add_module(geometry
  SOURCES ray_caster.cpp segment_shadows.cpp surface_support.cpp
  DEPS semfield_core semfield_physics embree OpenMP::OpenMP_CXX)
