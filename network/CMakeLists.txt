# drn::network: communication graph, multi-hop relay with delays, losses and node failures, behind a
# transport interface.
drn_add_library(network
  SOURCES
    src/in_process_network.cpp
  PUBLIC_DEPS drn::tracking Eigen3::Eigen
  PRIVATE_DEPS)
