semfield_add_module(eval
  SOURCES bse_metrics.cpp surface_metrics.cpp visibility.cpp rigid_alignment.cpp view_metrics.cpp
  DEPS semfield_core semfield_physics semfield_geometry semfield_mesh nanoflann::nanoflann
       OpenMP::OpenMP_CXX)
