# drn::tracking: motion and measurement models, EKF/UKF, gating, track management, delayed measurements.
drn_add_library(tracking
  SOURCES
    src/models.cpp
  PUBLIC_DEPS Eigen3::Eigen
  PRIVATE_DEPS)
