# Test plumbing shared by the test binaries (not a test itself). Link drn_test_support and include
#   run_drn.hpp     running the built drn: arguments, exit code, output, timeout, file-size cap
#                   (a test that runs drn also needs add_dependencies(<test> drn))
#   test_files.hpp  whole-file reads, scratch directories (removed), build-tree test directories
#                   (kept), ../shared/data paths and the skip when they are absent
# counting_allocator.hpp beside them is header-only and included by path, since it must be compiled
# into each binary that counts.
add_library(drn_test_support STATIC run_drn.cpp test_files.cpp)
target_include_directories(drn_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(drn_test_support PRIVATE DRN_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_link_libraries(drn_test_support PUBLIC GTest::gtest PRIVATE drn_options)
