# tests of drn::data
# capture I/O (.bin, .npy, drn convert)
drn_add_test(test_dca1000 SOURCES test_dca1000.cpp LIBS drn::data drn_test_support)
drn_add_test(test_npy SOURCES test_npy.cpp LIBS drn::data drn_test_support)
drn_add_test(test_capture_cli SOURCES test_capture_cli.cpp LIBS drn::data drn_test_support)
add_dependencies(test_capture_cli drn)
drn_add_test(test_capture_alloc SOURCES test_capture_alloc.cpp LIBS drn::data drn_test_support)
# radar configuration (.cfg, JSON, drn info); the CLI test runs the built drn
drn_add_test(test_radar_config SOURCES test_radar_config.cpp LIBS drn::data drn_test_support)
add_dependencies(test_radar_config drn)
