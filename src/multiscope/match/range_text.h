#pragma once
// The text of a range on the command line: "MIN:MAX", or one number for both
// (--angles, --scales). The ranges check their own bounds.
#include <string>

namespace multiscope::match {

// False when the text is not one finite number or two joined by ':'.
bool parse_range_text(const std::string& text, double& min, double& max);

}  // namespace multiscope::match
