semfield_add_module(baseline
  SOURCES tsdf_fusion.cpp frankot_chellappa.cpp surface_integration.cpp photometric_stereo.cpp
  DEPS semfield_core semfield_io semfield_physics OpenVDB::openvdb ${OpenCV_LIBS}
       OpenMP::OpenMP_CXX)
