#pragma once
// What an error that reached main() prints and the exit code it gives
// (docs/errors.md): one line on `err`, then 2 for bad input, 1 for a runtime
// failure (device, network, disk, timeout), 3 for anything else (a bug).
#include <exception>
#include <ostream>

namespace multiscope::cli {

int report_error(std::exception_ptr error, std::ostream& err);

}  // namespace multiscope::cli
