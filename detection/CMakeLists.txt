# drn::detection: 2-D CFAR, peak grouping, measurements with CRLB variances, the frame processor.
drn_add_library(detection
  SOURCES
    src/cfar.cpp
  PUBLIC_DEPS drn::dsp
  PRIVATE_DEPS)
