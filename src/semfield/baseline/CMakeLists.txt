semfield_add_module(baseline
  SOURCES tsdf_fusion.cpp frankot_chellappa.cpp surface_integration.cpp photometric_stereo.cpp
          se_shading.cpp
  DEPS semfield_core semfield_io semfield_physics semfield_geometry OpenVDB::openvdb ${OpenCV_LIBS}
       OpenMP::OpenMP_CXX)
