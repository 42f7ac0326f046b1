# Test plumbing shared by the test binaries (not a test itself): running the built drn
# (run_drn.hpp). Link drn_test_support and include "run_drn.hpp". counting_allocator.hpp beside it
# is header-only and included by path, since it must be compiled into each binary that counts.
add_library(drn_test_support STATIC run_drn.cpp)
target_include_directories(drn_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(drn_test_support PRIVATE DRN_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_link_libraries(drn_test_support PRIVATE drn_options)
# Whatever links the support library runs drn, so drn is built first.
add_dependencies(drn_test_support drn)
