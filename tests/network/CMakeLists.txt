# tests of drn::network
drn_add_test(test_network
  SOURCES test_in_process_network.cpp
  LIBS drn::network)
drn_add_test(test_network_tracking
  SOURCES test_network_tracking.cpp
  LIBS drn::network drn::tracking)
