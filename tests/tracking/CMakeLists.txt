# tests of drn::tracking
drn_add_test(test_tracking_models
  SOURCES test_measurement_models.cpp test_motion_models.cpp test_chi_square.cpp
  LIBS drn::tracking)
drn_add_test(test_tracking_filters
  SOURCES test_filters.cpp test_consistency.cpp test_imm.cpp
  LIBS drn::tracking)
drn_add_test(test_tracking_tracker
  SOURCES test_initiation.cpp test_tracker.cpp
  LIBS drn::tracking)
# Replaces the global operator new to count allocations: kept in its own binary.
drn_add_test(test_tracking_no_allocation
  SOURCES test_no_allocation.cpp
  LIBS drn::tracking)
