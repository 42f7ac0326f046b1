# drn::math: small header-only numerics shared by several libraries (special functions).
add_library(drn_math INTERFACE)
add_library(drn::math ALIAS drn_math)
set_target_properties(drn_math PROPERTIES EXPORT_NAME math)
target_include_directories(drn_math INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
install(TARGETS drn_math EXPORT drnTargets)
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
