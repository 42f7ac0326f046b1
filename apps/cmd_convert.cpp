// drn convert (placeholder until its issue lands)
#include <iostream>

#include "commands.hpp"
#include "drn/data/errors.hpp"

namespace drn::cli {

void register_convert(CLI::App& app) {
  auto* cmd = app.add_subcommand("convert", "(not yet available)");
  cmd->allow_extras();
  cmd->callback([] { throw InputError("drn convert is not implemented yet"); });
}

}  // namespace drn::cli
