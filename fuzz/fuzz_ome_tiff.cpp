// The OME-TIFF reader (record/ome_tiff_reader.h): the bytes of a recording
// file, every page read. The reader opens a path (libtiff), so each input is
// written to one scratch file of this process first.
#include <unistd.h>

#include <fstream>

#include "fuzz_input.h"
#include "multiscope/record/ome_tiff_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > 65536) return 0;
  static const std::string path = "fuzz-ome-tiff-" + std::to_string(getpid()) + ".ome.tif";
  {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(data), std::streamsize(size));
  }
  multiscope::fuzz::expect_only_input_errors([&] {
    multiscope::record::OmeTiffReader reader(path);
    reader.metadata();
    for (int page = 0; page < 64 && reader.next(); ++page) {
    }
  });
  return 0;
}
