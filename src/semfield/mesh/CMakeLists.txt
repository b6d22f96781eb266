semfield_add_module(mesh
  SOURCES extract.cpp mesh_ops.cpp
  DEPS semfield_core OpenVDB::openvdb OpenMP::OpenMP_CXX)
