#pragma once
// libtiff handles with their messages kept per handle (libtiff's default
// handlers are process-wide and print to stderr): the first error of a
// handle is what a RuntimeFailure or InputError then says.
#include <tiffio.h>

#include <memory>
#include <string>

namespace multiscope::record {

struct TiffMessages {
  std::string first_error;
  std::string last_warning;
};

struct TiffOptionsDeleter {
  void operator()(TIFFOpenOptions* o) const { TIFFOpenOptionsFree(o); }
};
using TiffOptionsPtr = std::unique_ptr<TIFFOpenOptions, TiffOptionsDeleter>;

// Options that route the handle's errors and warnings into `messages`,
// which must outlive the handle.
TiffOptionsPtr tiff_options(TiffMessages* messages);

}  // namespace multiscope::record
