// drn process (placeholder until its issue lands)
#include <iostream>

#include "commands.hpp"
#include "drn/data/errors.hpp"

namespace drn::cli {

void register_process(CLI::App& app) {
  auto* cmd = app.add_subcommand("process", "(not yet available)");
  cmd->allow_extras();
  cmd->callback([] { throw InputError("drn process is not implemented yet"); });
}

}  // namespace drn::cli
