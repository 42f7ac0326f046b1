// drn: dynamic radar networks of UAVs, from raw FMCW beat signals. Thin over the libraries.
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "drn/data/errors.hpp"
#include "interrupt.hpp"

namespace {

int run(int argc, char** argv) {
  CLI::App app{"drn: FMCW MIMO radar processing, tracking and planning for dynamic radar networks of UAVs"};
  app.require_subcommand(1);
  drn::cli::register_info(app);
  drn::cli::register_convert(app);
  drn::cli::register_synth(app);
  drn::cli::register_process(app);
  drn::cli::register_module_commands(app, argc, argv);  // demo, simulate, reproduce, microdoppler
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;  // usage errors are bad input
  } catch (const drn::InputError& e) {
    std::cerr << "drn: error: " << e.what() << "\n";
    return 2;
  } catch (const std::filesystem::filesystem_error& e) {
    // A path the commands did not check first (a file where a directory goes, a full or read-only
    // file system): the user's environment, not a defect of drn.
    std::cerr << "drn: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "drn: internal error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // Before any thread exists: every thread inherits the blocked SIGINT/SIGTERM (interrupt.hpp).
  drn::cli::install_interrupt_handling();
  const int code = run(argc, argv);
  drn::cli::interrupt_registry()->finish();  // an interrupt being handled ends the process here
  return code;
}
