semfield_add_module(render
  SOURCES compositing.cpp occupancy_grid.cpp ray_marcher.cpp
  DEPS semfield_core Eigen3::Eigen OpenMP::OpenMP_CXX)
