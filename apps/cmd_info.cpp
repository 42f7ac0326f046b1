// drn info (placeholder until its issue lands)
#include <iostream>

#include "commands.hpp"
#include "drn/data/errors.hpp"

namespace drn::cli {

void register_info(CLI::App& app) {
  auto* cmd = app.add_subcommand("info", "(not yet available)");
  cmd->allow_extras();
  cmd->callback([] { throw InputError("drn info is not implemented yet"); });
}

}  // namespace drn::cli
