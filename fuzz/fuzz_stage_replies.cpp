// The stage controllers' replies (stage/pi_gcs_reply.h, stage/zaber_reply.h):
// the bytes a PI GCS 2.0 or Zaber ASCII controller could send, split into
// lines as the drivers read them. The first byte picks the parser. A reply
// not of the protocol's form may only end in a GarbledReply (the device's
// failure, stage/controller.h).
#include <sstream>
#include <vector>

#include "fuzz_input.h"
#include "multiscope/stage/controller.h"
#include "multiscope/stage/pi_gcs_reply.h"
#include "multiscope/stage/zaber_reply.h"

namespace {
std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1 || size > 4096) return 0;
  namespace st = multiscope::stage;
  const uint8_t which = data[0] % 8;
  const std::string text = multiscope::fuzz::text_of(data + 1, size - 1);
  const std::vector<std::string> lines = lines_of(text);
  const std::vector<std::string> axes{"1", "2", "3"};
  try {
    switch (which) {
      case 0:
        for (const std::string& l : lines) st::gcs_line_continues(l);
        st::parse_gcs_axis_values(lines);
        break;
      case 1:
        st::parse_gcs_axis_numbers(lines, axes);
        break;
      case 2:
        st::parse_gcs_axis_flags(lines, axes);
        break;
      case 3:
        st::parse_gcs_axis_ids(lines);
        break;
      case 4:
        st::pi_error_text(st::parse_gcs_error(text));
        break;
      case 5:
        st::parse_gcs_motion_mask(text);
        break;
      default:
        for (const std::string& l : lines) {
          const st::ZaberMessage m = st::parse_zaber_message(l);
          st::zaber_flag_is_fault(m.flag);
          st::zaber_flag_text(m.flag);
          st::zaber_rejection_text(m.data);
        }
    }
  } catch (const st::GarbledReply&) {
  }
  return 0;
}
