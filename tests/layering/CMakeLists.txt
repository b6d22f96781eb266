# The build's layering rule (src/semfield/CMakeLists.txt): a module's include folder shows
# itself and the modules before it, no others. Probed with the compiler for every module: its
# own headers and core's are found, the next module's are not.
set(module_include "${PROJECT_BINARY_DIR}/module_include")
set(probe_core "semfield/core/error.h")
set(probe_io "semfield/io/dataset.h")
set(probe_plot "semfield/plot/line_chart.h")
set(probe_acquisition "semfield/acquisition/import.h")
set(probe_field "semfield/field/sdf_field.h")
set(probe_physics "semfield/physics/bse_model.h")
set(probe_geometry "semfield/geometry/ray_caster.h")
set(probe_render "semfield/render/ray_marcher.h")
set(probe_mesh "semfield/mesh/extract.h")
set(probe_sim "semfield/sim/simulate.h")
set(probe_train "semfield/train/trainer.h")
set(probe_baseline "semfield/baseline/tsdf_fusion.h")
set(probe_coarse "semfield/coarse/stereo.h")
set(probe_eval "semfield/eval/surface_metrics.h")
set(probe_measure "semfield/measure/height_profile.h")
set(probe_pipeline "semfield/pipeline/reconstruct.h")
set(probe_report "semfield/report/report.h")
set(probe_workflow "semfield/workflow/run.h")

function(layering_probe name module header expect)
  add_test(NAME layering.${name}
           COMMAND ${CMAKE_COMMAND} -DCOMPILER=${CMAKE_CXX_COMPILER}
                   -DINCLUDE=${module_include}/${module} -DHEADER=${header} -DEXPECT=${expect}
                   -DWORK=${CMAKE_CURRENT_BINARY_DIR}/probes/${name}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/compile_probe.cmake)
endfunction()

set(previous "")
foreach(module IN LISTS SEMFIELD_MODULE_ORDER)
  if(NOT DEFINED probe_${module})
    message(FATAL_ERROR "layering test: name a header of module '${module}' to probe")
  endif()
  layering_probe(${module}_sees_itself ${module} ${probe_${module}} found)
  layering_probe(${module}_sees_core ${module} ${probe_core} found)
  if(previous)
    layering_probe(${previous}_does_not_see_${module} ${previous} ${probe_${module}} missing)
  endif()
  set(previous ${module})
endforeach()
