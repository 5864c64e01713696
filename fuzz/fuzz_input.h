#pragma once
// What every fuzz target shares: the input as text, and the one rule they
// check besides the sanitizers: bad input may only end in an InputError
// (docs/errors.md). Anything else escaping (a std::out_of_range, a
// nlohmann::json exception, a cv::Exception) is a bug: the exception leaves
// LLVMFuzzerTestOneInput and libFuzzer reports it as a crash with the input.
#include <cstddef>
#include <cstdint>
#include <string>

#include "multiscope/common/error.h"

namespace multiscope::fuzz {

inline std::string text_of(const uint8_t* data, size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

// Runs `f`; an InputError is the expected answer to bad input.
template <class F>
void expect_only_input_errors(F&& f) {
  try {
    f();
  } catch (const InputError&) {
  }
}

}  // namespace multiscope::fuzz
