# drn::dsp: synthesizer, windows, FFT plans, clutter removal, TDM-MIMO, virtual array, angle estimation.
drn_add_library(dsp
  SOURCES
    # synthesizer
    src/synthesizer.cpp
    src/scene.cpp
    # processing chain
    src/windows.cpp
    src/fftw_support.cpp
    src/range_doppler_processor.cpp
    src/tdm_mimo.cpp
    src/angle_estimation.cpp
    src/peak_interpolation.cpp
  PUBLIC_DEPS drn::data Eigen3::Eigen
  PRIVATE_DEPS PkgConfig::FFTW3F nlohmann_json::nlohmann_json)
# synthesizer: sqrt without errno vectorises (sqrtps); complex products without the NaN/Inf recovery branch;
# no FMA contraction, so that the AVX-512/AVX2 kernel clones stay bit-identical to the baseline-ISA ones.
set_source_files_properties(src/synthesizer.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fcx-limited-range;-ffp-contract=off")
# range-Doppler kernels: no FMA contraction, so that the AVX-512 clones give the bits of the baseline-ISA code.
set_source_files_properties(src/range_doppler_processor.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
