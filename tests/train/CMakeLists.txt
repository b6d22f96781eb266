semfield_add_test(train_test SOURCES schedule_test.cpp losses_test.cpp)
semfield_add_test(trainer_test SOURCES trainer_test.cpp DEPS nlohmann_json::nlohmann_json)
semfield_add_test(coarse_priors_test SOURCES coarse_priors_test.cpp)
