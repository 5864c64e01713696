// The rig JSON (rig/rig_config.h): parsed, and when it parses, written back
// and parsed again (a rig the library accepts must survive its own writer).
#include "fuzz_input.h"
#include "multiscope/rig/rig_config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > 16384) return 0;
  const std::string text = multiscope::fuzz::text_of(data, size);
  multiscope::rig::RigConfig rig;
  try {
    rig = multiscope::rig::rig_from_json_text(text, "fuzz rig");
  } catch (const multiscope::InputError&) {
    return 0;
  }
  // Written by the library, read by the library: no InputError allowed.
  multiscope::rig::rig_from_json_text(multiscope::rig::rig_to_json_text(rig), "fuzz rig written back");
  return 0;
}
