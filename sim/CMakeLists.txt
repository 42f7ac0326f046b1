# drn::sim: the world (buildings, target random walk), radar platforms (UAVs, fixed, terrestrial),
# the scenario runner, the Monte Carlo runner, metrics and the scene picture.
drn_add_library(sim
  SOURCES
    src/scenario.cpp
    src/world.cpp
    src/simulation.cpp
    src/sensor_model.cpp
    src/signal_sensor.cpp
    src/signal_radar.cpp
    src/signal_study.cpp
    src/monte_carlo.cpp
    src/scene_plot.cpp
  PUBLIC_DEPS drn::tracking drn::planning drn::dsp drn::detection Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE_DEPS drn::data drn::math drn::network Threads::Threads drn::image)
