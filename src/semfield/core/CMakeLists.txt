semfield_add_module(core
  SOURCES camera.cpp stage.cpp scene_box.cpp error.cpp memory_budget.cpp form_removal.cpp
          triangle_mesh.cpp
  DEPS Eigen3::Eigen OpenMP::OpenMP_CXX)
