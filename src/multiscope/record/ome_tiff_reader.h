#pragma once
// Reads a recording's OME-TIFF back through libtiff, page after page, with
// the OME-XML of its first page (ome_xml.h). A file that was never closed
// (the process died) has its pages but no OME-XML: its metadata is then
// empty and only the pages are read.
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "multiscope/record/ome_xml.h"
#include "multiscope/record/tiff_io.h"

namespace multiscope::record {

class OmeTiffReader {
 public:
  // InputError naming the file: missing, not a TIFF, bad OME-XML.
  explicit OmeTiffReader(const std::string& path);
  ~OmeTiffReader();
  OmeTiffReader(const OmeTiffReader&) = delete;
  OmeTiffReader& operator=(const OmeTiffReader&) = delete;

  const OmeImage& metadata() const { return meta_; }
  bool has_ome_xml() const { return has_xml_; }
  uint64_t pages() const { return pages_; }
  bool bigtiff() const;
  // The next page as 8-bit grey, or nothing after the last. InputError for
  // a page that is not 8-bit grey or cannot be decoded.
  std::optional<cv::Mat> next();

 private:
  static constexpr uint64_t kMaxPagePixels = uint64_t(1) << 26;  // 8192 x 8192
  void check_fits(const std::string& page, uint32_t w, uint32_t h) const;

  std::string path_;
  TiffMessages messages_;
  TIFF* tif_ = nullptr;
  OmeImage meta_;
  bool has_xml_ = false;
  uint64_t pages_ = 0, next_ = 0;
};

}  // namespace multiscope::record
