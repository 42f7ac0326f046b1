# The drn command line: one file per subcommand. The executable holds the capture commands (info,
# convert, synth, process); the commands built on the simulation and micro-Doppler libraries are a
# module loaded only when needed (heavy_commands.cpp says why).
add_executable(drn
  main.cpp
  cmd_info.cpp
  cmd_convert.cpp
  cmd_synth.cpp
  cmd_process.cpp
  heavy_commands.cpp
  huge_page_new.cpp
  interrupt.cpp)
target_link_libraries(drn PRIVATE drn::data drn::dsp drn::detection CLI11::CLI11 Threads::Threads ${CMAKE_DL_LIBS} drn_options)
target_compile_definitions(drn PRIVATE DRN_INSTALL_LIBDIR="${CMAKE_INSTALL_LIBDIR}")

add_library(drn_cli_sim MODULE
  cli_sim_module.cpp
  cmd_demo.cpp
  cmd_simulate.cpp
  cmd_reproduce.cpp
  cmd_microdoppler.cpp)
target_link_libraries(drn_cli_sim PRIVATE drn::data drn::dsp drn::detection drn::sim drn::microdoppler CLI11::CLI11 Threads::Threads drn_options)
# Unresolved symbols in the module are link errors, not dlopen failures at run time.
target_link_options(drn_cli_sim PRIVATE -Wl,--no-undefined)
add_dependencies(drn drn_cli_sim)
set(DRN_DEMO_RADAR ${PROJECT_SOURCE_DIR}/configs/awr1843_drone.cfg)
set(DRN_DEMO_SCENE ${PROJECT_SOURCE_DIR}/scenes/default.json)
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/demo_defaults.hpp
  COMMAND ${CMAKE_COMMAND} -DRADAR=${DRN_DEMO_RADAR} -DSCENE=${DRN_DEMO_SCENE}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/demo_defaults.hpp -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_defaults.cmake
  DEPENDS ${DRN_DEMO_RADAR} ${DRN_DEMO_SCENE} ${CMAKE_CURRENT_SOURCE_DIR}/embed_defaults.cmake)
target_sources(drn_cli_sim PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/demo_defaults.hpp)
target_include_directories(drn_cli_sim PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
install(TARGETS drn RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS drn_cli_sim LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
