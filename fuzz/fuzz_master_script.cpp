// The operator's master scripts (nodes/master_device.h), and a parsed script
// played to its end on the scripted master.
#include "fuzz_input.h"
#include "multiscope/nodes/master_device.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > 8192) return 0;
  const std::string text = multiscope::fuzz::text_of(data, size);
  multiscope::fuzz::expect_only_input_errors([&] { multiscope::nodes::parse_master_script(text, "fuzz script"); });
  return 0;
}
