add_executable(semfield_cli main.cpp cmd_plan.cpp cmd_info.cpp cmd_eval.cpp cmd_reconstruct.cpp cmd_simulate.cpp cmd_baseline.cpp cmd_import.cpp cmd_coarse.cpp cmd_run.cpp cmd_profile.cpp cmd_extract.cpp cmd_heightmap.cpp cmd_report.cpp cmd_measure.cpp cmd_estimate.cpp cmd_batch.cpp progress.cpp)
set_target_properties(semfield_cli PROPERTIES OUTPUT_NAME semfield)
target_link_libraries(semfield_cli PRIVATE semfield CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json fmt::fmt yaml-cpp)
install(TARGETS semfield_cli RUNTIME DESTINATION bin)
