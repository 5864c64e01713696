#pragma once
// Each subcommand registers itself on the app and runs through a callback; the
// callbacks throw multiscope::InputError for bad input, which main() turns
// into one stderr line and exit code 2.
#include <CLI/CLI.hpp>

namespace multiscope::cli {

void add_match_command(CLI::App& app);
void add_example_command(CLI::App& app);

}  // namespace multiscope::cli
