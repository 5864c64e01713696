#include "multiscope/record/ome_tiff_reader.h"

#include <filesystem>

#include "multiscope/common/error.h"

namespace multiscope::record {

OmeTiffReader::OmeTiffReader(const std::string& path) : path_(path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path + ": no such file");
  TiffOptionsPtr o = tiff_options(&messages_);
  tif_ = TIFFOpenExt(path.c_str(), "r", o.get());
  if (!tif_)
    throw InputError(path + ": not a readable TIFF" +
                     (messages_.first_error.empty() ? "" : " (" + messages_.first_error + ")"));
  pages_ = TIFFNumberOfDirectories(tif_);
  char* desc = nullptr;
  if (TIFFGetField(tif_, TIFFTAG_IMAGEDESCRIPTION, &desc) && desc &&
      std::string(desc).find("<OME") != std::string::npos) {
    try {
      meta_ = parse_ome_xml(desc, path);
    } catch (...) {
      TIFFClose(tif_);
      throw;
    }
    has_xml_ = true;
  }
  uint32_t w = 0, h = 0;
  TIFFGetField(tif_, TIFFTAG_IMAGEWIDTH, &w);
  TIFFGetField(tif_, TIFFTAG_IMAGELENGTH, &h);
  if (!has_xml_) meta_.size_px = {int(w), int(h)};
}

OmeTiffReader::~OmeTiffReader() {
  if (tif_) TIFFClose(tif_);
}

bool OmeTiffReader::bigtiff() const { return TIFFIsBigTIFF(tif_) != 0; }

// A page's size is checked before its pixels are allocated: a header that
// claims 63992 x 65286 pixels (the fuzzer's) would take 4 GB. More than any
// camera's frame, or more pixels than an uncompressed file has bytes, is a
// bad file.
void OmeTiffReader::check_fits(const std::string& page, uint32_t w, uint32_t h) const {
  const uint64_t pixels = uint64_t(w) * h;
  if (pixels > kMaxPagePixels)
    throw InputError(page + ": " + std::to_string(w) + " x " + std::to_string(h) + " pixels, more than " +
                     std::to_string(kMaxPagePixels) + " in a page");
  uint16_t compression = COMPRESSION_NONE;
  TIFFGetFieldDefaulted(tif_, TIFFTAG_COMPRESSION, &compression);
  std::error_code ec;
  const uint64_t bytes = std::filesystem::file_size(path_, ec);
  if (compression == COMPRESSION_NONE && !ec && pixels > bytes)
    throw InputError(page + ": " + std::to_string(w) + " x " + std::to_string(h) +
                     " uncompressed pixels in a file of " + std::to_string(bytes) + " bytes");
}

std::optional<cv::Mat> OmeTiffReader::next() {
  if (next_ >= pages_) return std::nullopt;
  if (next_ > 0 && !TIFFReadDirectory(tif_))
    throw InputError(path_ + ": page " + std::to_string(next_) + " cannot be read (" + messages_.first_error + ")");
  const std::string page = path_ + ": page " + std::to_string(next_);
  uint32_t w = 0, h = 0, rows = 0;
  uint16_t bits = 0, spp = 1, photometric = PHOTOMETRIC_MINISBLACK;
  TIFFGetField(tif_, TIFFTAG_IMAGEWIDTH, &w);
  TIFFGetField(tif_, TIFFTAG_IMAGELENGTH, &h);
  TIFFGetFieldDefaulted(tif_, TIFFTAG_BITSPERSAMPLE, &bits);
  TIFFGetFieldDefaulted(tif_, TIFFTAG_SAMPLESPERPIXEL, &spp);
  TIFFGetFieldDefaulted(tif_, TIFFTAG_ROWSPERSTRIP, &rows);
  TIFFGetField(tif_, TIFFTAG_PHOTOMETRIC, &photometric);
  if (bits != 8 || spp != 1 || photometric != PHOTOMETRIC_MINISBLACK || TIFFIsTiled(tif_))
    throw InputError(page + ": not 8-bit grey in strips");
  if (w == 0 || h == 0 || w > 65536 || h > 65536) throw InputError(page + ": bad size");
  check_fits(page, w, h);
  cv::Mat img(int(h), int(w), CV_8UC1);
  rows = std::min(std::max(rows, uint32_t(1)), h);
  const uint32_t strips = TIFFNumberOfStrips(tif_);
  for (uint32_t s = 0; s < strips; ++s) {
    const uint32_t y = s * rows;
    if (y >= h) break;
    const tmsize_t want = tmsize_t(std::min(rows, h - y)) * tmsize_t(w);
    if (TIFFReadEncodedStrip(tif_, s, img.ptr(int(y)), want) != want)
      throw InputError(page + ": strip " + std::to_string(s) + " cannot be read" +
                       (messages_.first_error.empty() ? "" : " (" + messages_.first_error + ")"));
  }
  ++next_;
  return img;
}

}  // namespace multiscope::record
