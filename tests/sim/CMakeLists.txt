drn_add_test(test_sim_world SOURCES test_world.cpp LIBS drn::sim drn::planning drn::data)
drn_add_test(test_sim_scenario SOURCES test_scenario.cpp LIBS drn::sim drn::data nlohmann_json::nlohmann_json)
drn_add_test(test_sim_monte_carlo SOURCES test_monte_carlo.cpp LIBS drn::sim)
drn_add_test(test_sim_signal_sensor SOURCES test_signal_sensor.cpp LIBS drn::sim drn::data drn::dsp drn::detection)
drn_add_test(test_sim_signal_end_to_end SOURCES test_signal_end_to_end.cpp LIBS drn::sim)
drn_add_test(test_sim_signal_errors SOURCES test_signal_errors.cpp LIBS drn::sim)
# Scenario keys bounded with a reason, and run-time scenario errors that name the file and key
drn_add_test(test_sim_scenario_bounds SOURCES test_scenario_bounds.cpp LIBS drn::sim drn::data nlohmann_json::nlohmann_json)
