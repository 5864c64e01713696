// The model file (`multiscope match --save-model`, match/ncc_model.h): the
// bytes of a file handed to --model. A model that loads is serialised again
// and must load again.
#include "fuzz_input.h"
#include "multiscope/match/ncc_model.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > 65536) return 0;
  const std::string bytes = multiscope::fuzz::text_of(data, size);
  multiscope::fuzz::expect_only_input_errors([&] {
    const multiscope::match::NccModel m = multiscope::match::NccModel::deserialize(bytes, "fuzz model");
    multiscope::match::NccModel::deserialize(m.serialize(), "fuzz model written back");
  });
  return 0;
}
