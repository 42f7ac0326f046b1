# drn_add_library(NAME SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
# One library target per folder, alias drn::NAME, headers under FOLDER/include/drn/NAME.
function(drn_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(drn_${name} ${ARG_SOURCES})
  add_library(drn::${name} ALIAS drn_${name})
  set_target_properties(drn_${name} PROPERTIES OUTPUT_NAME drn_${name} EXPORT_NAME ${name})
  target_include_directories(drn_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(drn_${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE drn_options ${ARG_PRIVATE_DEPS})
  install(TARGETS drn_${name} EXPORT drnTargets
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

# drn_add_test(NAME SOURCES ... LIBS ...): one GoogleTest binary, its tests registered with CTest.
# Tests run with the repository root as working directory so ../shared/data resolves.
function(drn_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main drn_options)
  target_compile_definitions(${name} PRIVATE DRN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    DRN_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60)
endfunction()
