#pragma once
// SIGINT and SIGTERM ask a long-running command to stop: the returned flag
// turns true and stays true; the command's loop looks at it every turn.
// No SA_RESTART, so a blocking poll returns at once.
#include <atomic>

namespace multiscope::cli {

const std::atomic<bool>& install_stop_signals();

}  // namespace multiscope::cli
