// The web API's requests (web/api_requests.h): the bodies of the POST routes
// and the query strings and path numbers of the GET routes, as the web node
// reads them. The first byte picks the route; the query string is split by
// cpp-httplib's own parser, as the server does.
#include <httplib.h>

#include "fuzz_input.h"
#include "multiscope/web/api_requests.h"
#include "multiscope/web/levels_text.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1 || size > 8192) return 0;
  namespace w = multiscope::web;
  const uint8_t route = data[0] % 10;
  const std::string text = multiscope::fuzz::text_of(data + 1, size - 1);
  multiscope::fuzz::expect_only_input_errors([&] {
    switch (route) {
      case 0:
        w::parse_jog(text);
        break;
      case 1:
        w::parse_move_to(text);
        break;
      case 2:
        w::parse_stop_reason(text);
        break;
      case 3: {
        const w::LevelsRequest l = w::parse_levels(text);
        w::with_levels("median:3|levels:black=10,white=200", {l.black, l.white});
        break;
      }
      case 4:
        w::parse_center(text, 3);
        break;
      case 5: {  // GET /api/views/N/frame?after=SEQ, GET /api/frames?after=SEQ&max_age_ms=MS
        httplib::Params params;
        httplib::detail::parse_query_text(text, params);
        w::query_number(params, "after", 0);
        w::parse_frames_query(params);
        break;
      }
      case 6:
        w::parse_focus_part(text);
        break;
      case 7:
        w::view_index(text);
        break;
      case 8:
        w::parse_assemble(text, 3);
        break;
      default:
        w::parse_master(text);
        break;
    }
  });
  return 0;
}
