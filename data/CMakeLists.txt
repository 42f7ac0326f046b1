# drn::data: radar configuration (TI .cfg, JSON, board presets) and ADC capture I/O (.bin, .npy).
drn_add_library(data
  SOURCES
    # radar configuration
    src/radar_config.cpp
    src/ti_cfg.cpp
    src/radar_json.cpp
    src/boards.cpp
    src/radar_info.cpp
    # capture I/O
    src/capture.cpp
    src/dca1000_bin.cpp
    src/npy.cpp
  PUBLIC_DEPS
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
