semfield_add_module(geometry
  SOURCES ray_caster.cpp segment_shadows.cpp
  DEPS semfield_core semfield_physics embree OpenMP::OpenMP_CXX)
