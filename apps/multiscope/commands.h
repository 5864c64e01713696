#pragma once
// Each subcommand registers itself on the app and runs through a callback; the
// callbacks throw the library's error classes, which main() turns into one
// stderr line and an exit code (docs/errors.md): InputError 2, RuntimeFailure 1,
// anything else 3.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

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
void add_stage_command(CLI::App& app);
void add_devices_command(CLI::App& app);
void add_camera_command(CLI::App& app);
void add_track_command(CLI::App& app);
void add_record_command(CLI::App& app);
void add_focus_command(CLI::App& app);

}  // namespace multiscope::cli
