// drn info --radar CFG [--board NAME]: load and validate a radar configuration (TI .cfg or drn
// JSON) and print the figures derived from it (SIGNAL-MODEL.md formulas).
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "commands.hpp"
#include "drn/data/errors.hpp"
#include "drn/data/radar_config.hpp"

namespace drn::cli {

namespace {

struct InfoOptions {
  std::string radar;
  std::string board;
};

std::string board_help() {
  std::string list;
  for (const auto& b : known_boards()) list += (list.empty() ? "" : ", ") + b;
  return "antenna geometry preset (" + list + "); default: the JSON file's geometry, else awr1843boost";
}

}  // namespace

void register_info(CLI::App& app) {
  auto options = std::make_shared<InfoOptions>();
  auto* cmd = app.add_subcommand(
      "info", "Validate a radar configuration and print range, velocity, IF, frame and virtual-array figures");
  cmd->add_option("--radar", options->radar, "radar configuration: TI mmWave CLI .cfg or drn radar .json")
      ->required();
  cmd->add_option("--board", options->board, board_help());
  cmd->callback([options] {
    const std::optional<std::string> board =
        options->board.empty() ? std::nullopt : std::optional<std::string>(options->board);
    const RadarConfig config = load_radar(options->radar, board);
    std::cout << format_info(config);
  });
}

}  // namespace drn::cli
