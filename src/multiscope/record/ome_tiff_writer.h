#pragma once
// One camera's frames as an OME-TIFF through libtiff: one uncompressed
// 8-bit page per frame, appended as it comes; the OME-XML (ome_xml.h) goes
// into the first page's ImageDescription when the file closes.
//
// Three things are arranged so that the file is readable whatever happens:
// - The OME-XML has its space reserved ahead (a block of the file grown,
//   doubling, before it is needed), so closing never makes the file grow.
// - A write that fails (a full disk, a file-size limit) leaves the pages
//   written before it: the file is cut back to the last whole page, that
//   page ends the chain, the metadata of those pages is written into its
//   reserved space, and the failure is a RuntimeFailure saying so.
// - The file is a classic TIFF until the next page would take it past
//   `bigtiff_threshold_bytes` (4 GiB, what classic offsets can reach); then
//   its directories are rewritten as BigTIFF ones in place (tiff_layout.h;
//   pixels are not copied) and libtiff appends the rest as BigTIFF.
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "multiscope/record/ome_xml.h"
#include "multiscope/record/tiff_io.h"

namespace multiscope::record {

struct OmeTiffWriterOptions {
  std::string path;
  std::string image_name;  // the camera's name, OME Image Name
  cv::Size size_px;
  std::optional<double> physical_size_x_um, physical_size_y_um;
  uint64_t bigtiff_threshold_bytes = (uint64_t(1) << 32) - 1;
};

class OmeTiffWriter {
 public:
  // Creates (truncates) the file. InputError for a bad size; RuntimeFailure
  // when the file cannot be made.
  explicit OmeTiffWriter(OmeTiffWriterOptions options);
  ~OmeTiffWriter();  // closes, reporting nothing
  OmeTiffWriter(const OmeTiffWriter&) = delete;
  OmeTiffWriter& operator=(const OmeTiffWriter&) = delete;

  // Appends one page. InputError for a frame of another size or type.
  // RuntimeFailure when the file system refuses: the file is then closed
  // with the pages written so far (see above), and further writes throw.
  void write(const cv::Mat& image, const OmePlane& plane);
  // Writes the metadata and closes. A file of no pages is removed (a TIFF
  // needs one). RuntimeFailure when the file system refuses.
  void close();

  uint64_t planes() const { return planes_; }
  uint64_t bytes() const { return good_end_; }  // the file's size after the last whole page
  bool bigtiff() const { return big_; }
  bool closed() const { return closed_; }
  const std::string& path() const { return opt_.path; }

  // What a file-system error number means for a recording ("the disk is full").
  static std::string describe_errno(int err);

  struct Io;  // libtiff's client I/O on our file descriptor (ome_tiff_writer.cpp)

 private:
  void open_tiff(const char* mode);
  void grow_reserve(uint64_t need);
  void switch_to_bigtiff();
  void write_page(const cv::Mat& image);
  void write_metadata();
  [[noreturn]] void fail(const std::string& what);
  uint64_t metadata_size(uint64_t planes, size_t more_xml) const;

  OmeTiffWriterOptions opt_;
  OmeImage header_;
  std::unique_ptr<Io> io_;
  TiffMessages messages_;
  TIFF* tif_ = nullptr;
  bool big_ = false, closed_ = false;
  uint64_t planes_ = 0;
  std::string planes_xml_;
  uint64_t reserve_at_ = 0, reserve_bytes_ = 0;  // the OME-XML's space
  uint64_t first_ifd_ = 0, last_ifd_ = 0;        // of the pages written
  uint64_t good_end_ = 0;                        // file size after the last whole page
};

}  // namespace multiscope::record
