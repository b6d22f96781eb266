# The batch workflow's files (batch/: the Snakefile and its Python), which `semfield batch`
# writes into its output folder: the program carries them and needs no file beside it.
set(batch_sources)
foreach(pair "Snakefile:kBatchSnakefile" "batch.py:kBatchScript" "slurm_status.py:kBatchSlurmStatus")
  string(REPLACE ":" ";" pair "${pair}")
  list(GET pair 0 file)
  list(GET pair 1 symbol)
  set(embedded "${CMAKE_CURRENT_BINARY_DIR}/batch_${symbol}.cpp")
  add_custom_command(
    OUTPUT "${embedded}"
    COMMAND "${CMAKE_COMMAND}" "-DINPUT=${PROJECT_SOURCE_DIR}/batch/${file}" "-DOUTPUT=${embedded}"
            "-DSYMBOL=${symbol}" -P "${PROJECT_SOURCE_DIR}/cmake/EmbedText.cmake"
    DEPENDS "${PROJECT_SOURCE_DIR}/batch/${file}" "${PROJECT_SOURCE_DIR}/cmake/EmbedText.cmake"
    COMMENT "Embedding batch/${file}"
    VERBATIM)
  list(APPEND batch_sources "${embedded}")
endforeach()

semfield_add_module(workflow
  SOURCES coarse_dataset.cpp baseline_result.cpp simulated_acquisition.cpp run.cpp
          height_maps.cpp profile.cpp coarse_mesh.cpp extraction.cpp surface_measurement.cpp
          batch.cpp ${batch_sources}
  DEPS semfield_core semfield_io semfield_plot semfield_acquisition semfield_geometry semfield_sim semfield_baseline
       semfield_coarse semfield_measure semfield_pipeline semfield_report
       nlohmann_json::nlohmann_json spdlog::spdlog fmt::fmt)
