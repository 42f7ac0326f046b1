# tests of drn::detection
drn_add_test(test_detection_cfar SOURCES test_cfar.cpp LIBS drn::detection)
