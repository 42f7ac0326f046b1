# The drn command line: one file per subcommand.
add_executable(drn
  main.cpp
  cmd_info.cpp
  cmd_convert.cpp
  cmd_synth.cpp
  cmd_process.cpp
  cmd_demo.cpp
  cmd_simulate.cpp
  cmd_reproduce.cpp)
target_link_libraries(drn PRIVATE drn::data drn::dsp drn::detection drn::sim CLI11::CLI11 Threads::Threads drn_options)
install(TARGETS drn RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
