#pragma once
// Top-view pictures of traced runs (the article's Fig. 3): buildings shaded by height, radar positions
// and UAV trajectories, the true target track and one node's estimated track, and the stretches where
// no radar of the network saw the target (NLOS) marked on the true track. One panel per run, side by side.
#include <span>
#include <string>

#include "drn/sim/scenario.hpp"
#include "drn/sim/simulation.hpp"

namespace drn::sim {

/// Writes a PNG with one panel per run (each must have a trace). Throws drn::InputError if the file
/// cannot be written.
void write_scene_png(const std::string& path, const Scenario& scenario, std::span<const RunResult* const> runs);

/// A line plot (x, several named y series) as PNG, for the fig4 curves.
struct PlotSeries {
  std::string name;
  std::vector<double> y;
};
void write_line_plot_png(const std::string& path, const std::string& title, const std::string& x_label,
                         const std::string& y_label, const std::vector<double>& x, const std::vector<PlotSeries>& series,
                         bool log_x);

}  // namespace drn::sim
