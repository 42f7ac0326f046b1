# drn::dsp: synthesizer, windows, FFT plans, clutter removal, TDM-MIMO, virtual array, angle estimation.
drn_add_library(dsp
  SOURCES
    # synthesizer
    src/synthesizer.cpp
    src/scene.cpp
    # processing chain
    src/windows.cpp
  PUBLIC_DEPS drn::data Eigen3::Eigen
  PRIVATE_DEPS PkgConfig::FFTW3F nlohmann_json::nlohmann_json)
