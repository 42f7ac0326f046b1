// drn synth (placeholder until its issue lands)
#include <iostream>

#include "commands.hpp"
#include "drn/data/errors.hpp"

namespace drn::cli {

void register_synth(CLI::App& app) {
  auto* cmd = app.add_subcommand("synth", "(not yet available)");
  cmd->allow_extras();
  cmd->callback([] { throw InputError("drn synth is not implemented yet"); });
}

}  // namespace drn::cli
