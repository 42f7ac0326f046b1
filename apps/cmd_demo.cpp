// drn demo (placeholder until its issue lands)
#include <iostream>

#include "commands.hpp"
#include "drn/data/errors.hpp"

namespace drn::cli {

void register_demo(CLI::App& app) {
  auto* cmd = app.add_subcommand("demo", "(not yet available)");
  cmd->allow_extras();
  cmd->callback([] { throw InputError("drn demo is not implemented yet"); });
}

}  // namespace drn::cli
