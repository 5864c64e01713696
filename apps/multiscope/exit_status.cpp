#include "exit_status.h"

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>

#include "multiscope/common/error.h"

namespace multiscope::cli {

int report_error(std::exception_ptr error, std::ostream& err) {
  try {
    std::rethrow_exception(error);
  } catch (const CLI::ParseError& e) {
    err << "multiscope: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const InputError& e) {
    err << "multiscope: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const RuntimeFailure& e) {
    err << "multiscope: " << e.what() << "\n";
    return kExitRuntimeFailure;
  } catch (const cv::Exception& e) {
    // The library turns what OpenCV says of user input (a file that does not
    // decode) into InputError; one that gets here is ours.
    err << "multiscope: internal error: " << e.err << "\n";
    return kExitInternalError;
  } catch (const std::exception& e) {
    err << "multiscope: internal error: " << e.what() << "\n";
    return kExitInternalError;
  } catch (...) {
    err << "multiscope: internal error: an exception of unknown type\n";
    return kExitInternalError;
  }
}

}  // namespace multiscope::cli
