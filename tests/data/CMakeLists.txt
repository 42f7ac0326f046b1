# tests of drn::data
# capture I/O (.bin, .npy, drn convert)
drn_add_test(test_dca1000 SOURCES test_dca1000.cpp LIBS drn::data)
drn_add_test(test_npy SOURCES test_npy.cpp LIBS drn::data)
