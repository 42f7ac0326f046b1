// Entry point of libdrn_cli_sim.so, the module holding the subcommands built on the simulation
// and micro-Doppler libraries (see heavy_commands.cpp).
#include "commands.hpp"
#include "interrupt.hpp"

// The executable's interrupt registry (interrupt.hpp): the module's own copy of interrupt_registry()
// points to it, so that Ctrl-C removes the outputs the module's commands have begun.
extern "C" void drn_cli_attach_interrupts(drn::cli::InterruptRegistry* registry) {
  drn::cli::interrupt_registry() = registry;
}

extern "C" void drn_cli_register_module_commands(CLI::App& app) {
  drn::cli::register_demo(app);
  drn::cli::register_simulate(app);
  drn::cli::register_reproduce(app);
  drn::cli::register_microdoppler(app);
}
