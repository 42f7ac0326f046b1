# drn::tracking: motion and measurement models, EKF/UKF, gating, track management, delayed measurements.
drn_add_library(tracking
  SOURCES
    src/radar_measurement.cpp
    src/measurement_models.cpp
    src/motion_models.cpp
    src/chi_square.cpp
    src/filter.cpp
    src/imm.cpp
    src/initiation.cpp
    src/tracker.cpp
  PUBLIC_DEPS Eigen3::Eigen
  PRIVATE_DEPS drn::math)
