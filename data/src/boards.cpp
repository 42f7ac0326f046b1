// Board antenna presets (SIGNAL-MODEL.md, "Board antenna presets"), in half-wavelengths (h, v).
#include <algorithm>

#include "drn/data/errors.hpp"
#include "drn/data/radar_config.hpp"

namespace drn {

std::vector<std::string> known_boards() { return {"awr1843boost", "iwr1843boost", "ula"}; }

AntennaGeometry board_geometry(const std::string& name, int num_tx, int num_rx) {
  AntennaGeometry g;
  g.board = name;
  if (name == "awr1843boost" || name == "iwr1843boost") {
    g.rx_h = {0, 1, 2, 3};
    g.rx_v = {0, 0, 0, 0};
    g.tx_h = {0, 2, 4};
    g.tx_v = {0, 1, 0};
    return g;
  }
  if (name == "ula") {
    for (int r = 0; r < num_rx; ++r) {
      g.rx_h.push_back(r);
      g.rx_v.push_back(0);
    }
    for (int t = 0; t < num_tx; ++t) {
      g.tx_h.push_back(static_cast<double>(t) * num_rx);
      g.tx_v.push_back(0);
    }
    return g;
  }
  std::string list;
  for (const auto& b : known_boards()) list += (list.empty() ? "" : ", ") + b;
  throw ConfigError("unknown board '" + name + "'; known boards: " + list);
}

}  // namespace drn
