#pragma once
// Each subcommand registers itself on the app and runs through a callback; the
// callbacks throw multiscope::InputError for bad input, which main() turns
// into one stderr line and exit code 2.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "multiscope/geometry/view_geometry.h"

namespace multiscope::cli {

void add_match_command(CLI::App& app);
void add_example_command(CLI::App& app);
void add_rig_command(CLI::App& app);
void add_simulate_command(CLI::App& app);
void add_calibrate_command(CLI::App& app);
void add_filter_command(CLI::App& app);
void add_histogram_command(CLI::App& app);
void add_spectrum_command(CLI::App& app);
void add_experiment_command(CLI::App& app);
void add_demo_command(CLI::App& app);
void add_parts_command(CLI::App& app);
void add_node_command(CLI::App& app);
void add_keys_command(CLI::App& app);
void add_web_command(CLI::App& app);
void add_task_command(CLI::App& app);
void add_serve_command(CLI::App& app);
void add_focus_command(CLI::App& app);

// A view's geometry as JSON (shared by rig show and calibrate).
nlohmann::json view_json(const geometry::ViewGeometry& g);

}  // namespace multiscope::cli
