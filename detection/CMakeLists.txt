# drn::detection: 2-D CFAR, peak grouping, measurements with CRLB variances, the frame processor,
# heat-map PNGs.
# The plots (src/plot_render.cpp) are drawn with drn::image's rasteriser, not OpenCV: a `drn process`
# run loads no OpenCV library (they took ~20 ms of its ~85 ms to load, even when loaded on first use).
drn_add_library(detection
  SOURCES
    src/cfar.cpp
    src/peaks.cpp
    src/measurement.cpp
    src/frame_processor.cpp
    src/plots.cpp
    src/plot_render.cpp
  PUBLIC_DEPS drn::dsp
  PRIVATE_DEPS Threads::Threads drn::math drn::data drn::image)
