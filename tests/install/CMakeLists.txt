# cmake --install into a scratch prefix, then configure, build and run examples/consumer against it:
# proves that find_package(drn) and the exported drn:: targets work from an install tree.
add_test(NAME install.find_package_consumer
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer.cmake)
set_tests_properties(install.find_package_consumer PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)
