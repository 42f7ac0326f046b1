# drn::planning: Fisher information of the target state, A/D/E-optimal criteria, the constrained
# next-waypoint optimiser of each UAV, and the line-of-sight / obstacle interface.
drn_add_library(planning
  SOURCES
    src/noise_models.cpp
    src/environment.cpp
    src/fisher_information.cpp
    src/waypoint_planner.cpp
  PUBLIC_DEPS drn::tracking Eigen3::Eigen
  PRIVATE_DEPS drn::data)
