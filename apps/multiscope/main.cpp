#include <iostream>
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>

#include "commands.h"
#include "exit_status.h"
#include "multiscope/common/error.h"

int main(int argc, char** argv) {
  // The library works on small images where OpenCV's worker threads cost more
  // in wake-ups than they save; one thread also makes timings repeatable.
  cv::setNumThreads(1);
  CLI::App app{"multiscope: vision for micromanipulation through several magnifications"};
  app.require_subcommand(1);
  multiscope::cli::add_match_command(app);
  multiscope::cli::add_example_command(app);
  multiscope::cli::add_rig_command(app);
  multiscope::cli::add_simulate_command(app);
  multiscope::cli::add_calibrate_command(app);
  multiscope::cli::add_filter_command(app);
  multiscope::cli::add_histogram_command(app);
  multiscope::cli::add_spectrum_command(app);
  multiscope::cli::add_focus_command(app);
  multiscope::cli::add_experiment_command(app);
  multiscope::cli::add_demo_command(app);
  multiscope::cli::add_parts_command(app);
  multiscope::cli::add_node_command(app);
  multiscope::cli::add_keys_command(app);
  multiscope::cli::add_task_command(app);
  multiscope::cli::add_serve_command(app);
  multiscope::cli::add_web_command(app);
  multiscope::cli::add_stage_command(app);
  multiscope::cli::add_devices_command(app);
  multiscope::cli::add_camera_command(app);
  multiscope::cli::add_track_command(app);
  multiscope::cli::add_record_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (...) {
    return multiscope::cli::report_error(std::current_exception(), std::cerr);
  }
  return 0;
}
