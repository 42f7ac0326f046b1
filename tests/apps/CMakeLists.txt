# tests of the drn command line (apps/): bad input refused with exit code 2 and no output left
drn_add_test(test_apps_cli_bad_input SOURCES test_cli_bad_input.cpp LIBS drn::data drn_test_support)
add_dependencies(test_apps_cli_bad_input drn)
# Ctrl-C / SIGTERM during the long commands: exit 130 / 143, unfinished outputs removed (apps/interrupt.hpp)
drn_add_test(test_apps_interrupt SOURCES test_interrupt.cpp LIBS drn_test_support)
add_dependencies(test_apps_interrupt drn)
