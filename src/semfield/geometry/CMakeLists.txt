semfield_add_module(geometry
  SOURCES ray_caster.cpp
  DEPS semfield_core embree OpenMP::OpenMP_CXX)
