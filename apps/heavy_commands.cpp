// The subcommands built on the simulation and micro-Doppler libraries (demo, simulate, reproduce,
// microdoppler) live in a module, libdrn_cli_sim.so (cli_sim_module.cpp): those libraries pull in
// OpenCV, Eigen-heavy tracking and planning code and ~30 shared libraries in all, whose loading
// cost every `drn` start ~25 ms on the development machine (`drn --help` 34 ms, a 20-frame
// `drn process` ~60 ms in all). The module is loaded only when the command line may name one of them.
#include <dlfcn.h>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.hpp"
#include "interrupt.hpp"

namespace drn::cli {

namespace {

const char* const kModule = "libdrn_cli_sim.so";

// The build tree puts the module beside the executable; an install puts it in the library directory.
std::vector<std::string> module_candidates() {
  std::vector<std::string> c;
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    c.push_back((exe.parent_path() / kModule).string());
    c.push_back((exe.parent_path().parent_path() / DRN_INSTALL_LIBDIR / kModule).string());
  }
  c.emplace_back(kModule);  // the dynamic loader's search path (RUNPATH, LD_LIBRARY_PATH, ...)
  return c;
}

}  // namespace

void register_module_commands(CLI::App& app, int argc, char** argv) {
  static const char* const kInExecutable[] = {"info", "convert", "synth", "process"};
  if (argc >= 2) {
    for (const char* name : kInExecutable)
      if (std::string(argv[1]) == name) return;  // that command does not need the module
  }
  std::string errors;
  for (const std::string& path : module_candidates()) {
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);  // never closed: its callbacks run later
    if (handle == nullptr) {
      errors += std::string(errors.empty() ? "" : "; ") + dlerror();
      continue;
    }
    // The module's commands register their unfinished outputs with this executable's registry.
    using Attach = void (*)(InterruptRegistry*);
    if (auto attach = reinterpret_cast<Attach>(dlsym(handle, "drn_cli_attach_interrupts")))
      attach(interrupt_registry());
    using Register = void (*)(CLI::App&);
    if (auto reg = reinterpret_cast<Register>(dlsym(handle, "drn_cli_register_module_commands"))) {
      reg(app);
      return;
    }
    errors += "; " + path + " has no drn_cli_register_module_commands";
  }
  // Without the module, its commands still parse, and say why they cannot run.
  for (const char* name : {"demo", "simulate", "reproduce", "microdoppler"}) {
    auto* cmd = app.add_subcommand(name, std::string("(unavailable: ") + kModule + " not found)");
    cmd->allow_extras();
    cmd->callback([errors, name] {
      throw std::runtime_error(std::string("drn ") + name + " needs " + kModule + ", which could not be loaded: " + errors);
    });
  }
}

}  // namespace drn::cli
