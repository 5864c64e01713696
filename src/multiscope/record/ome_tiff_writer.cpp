#include "multiscope/record/ome_tiff_writer.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "multiscope/common/error.h"
#include "multiscope/record/tiff_layout.h"

namespace multiscope::record {

namespace {
constexpr uint64_t kFirstReserve = 64 * 1024;  // about 180 planes of metadata
constexpr uint64_t kPageOverhead = 4096;       // a page's directory and tags, generously
constexpr uint16_t kImageDescription = 270;
const char* kPlaceholder = "multiscope recording not closed: the OME-XML is written here when the recording closes";
}  // namespace

// Our file descriptor as libtiff's file. After a failure every write is
// refused, so that libtiff's clean-up cannot touch what is being saved.
struct OmeTiffWriter::Io {
  int fd = -1;
  int error = 0;  // errno of the first failed write
  bool failed = false;

  static tmsize_t read(thandle_t h, void* buf, tmsize_t n) {
    const Io* io = static_cast<Io*>(h);
    tmsize_t done = 0;
    while (done < n) {
      const ssize_t r = ::read(io->fd, static_cast<char*>(buf) + done, size_t(n - done));
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) break;
      done += r;
    }
    return done;
  }
  static tmsize_t write(thandle_t h, void* buf, tmsize_t n) {
    Io* io = static_cast<Io*>(h);
    if (io->failed) return -1;
    tmsize_t done = 0;
    while (done < n) {
      const ssize_t w = ::write(io->fd, static_cast<const char*>(buf) + done, size_t(n - done));
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) {
        io->failed = true;
        io->error = w < 0 ? errno : ENOSPC;
        break;
      }
      done += w;
    }
    return done;
  }
  static toff_t seek(thandle_t h, toff_t off, int whence) {
    const off_t r = ::lseek(static_cast<Io*>(h)->fd, off_t(off), whence);
    return r < 0 ? toff_t(-1) : toff_t(r);
  }
  static int close(thandle_t) { return 0; }  // the writer closes the descriptor itself
  static toff_t size(thandle_t h) {
    struct stat st {};
    return ::fstat(static_cast<Io*>(h)->fd, &st) == 0 ? toff_t(st.st_size) : 0;
  }
  static int map(thandle_t, void**, toff_t*) { return 0; }
  static void unmap(thandle_t, void*, toff_t) {}
};

std::string OmeTiffWriter::describe_errno(int err) {
  switch (err) {
    case ENOSPC:
      return "the disk is full";
    case EFBIG:
      return "the file reached the size limit of this process or file system";
    case EDQUOT:
      return "the disk quota is used up";
    default:
      return std::strerror(err);
  }
}

OmeTiffWriter::OmeTiffWriter(OmeTiffWriterOptions options) : opt_(std::move(options)), io_(std::make_unique<Io>()) {
  if (opt_.size_px.width <= 0 || opt_.size_px.height <= 0)
    throw InputError(opt_.path + ": the frame size must be positive");
  header_.name = opt_.image_name;
  header_.size_px = opt_.size_px;
  header_.physical_size_x_um = opt_.physical_size_x_um;
  header_.physical_size_y_um = opt_.physical_size_y_um;
  io_->fd = ::open(opt_.path.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (io_->fd < 0) throw RuntimeFailure(opt_.path + ": cannot create (" + std::strerror(errno) + ")");
  try {
    const uint64_t page = uint64_t(opt_.size_px.area()) + kPageOverhead;
    big_ = 16 + kFirstReserve + page > opt_.bigtiff_threshold_bytes;
    open_tiff(big_ ? "w8l" : "wl");
    // Bytes 8..15 stay free of pixels, for a BigTIFF header should the file grow past the threshold.
    const uint8_t zeros[16] = {};
    const uint64_t size = Io::size(io_.get());
    if (size < 16) write_at(io_->fd, size, zeros, size_t(16 - size), opt_.path);
    good_end_ = 16;
    grow_reserve(kFirstReserve);
  } catch (...) {
    if (tif_) TIFFClose(tif_);
    ::close(io_->fd);
    ::unlink(opt_.path.c_str());
    throw;
  }
}

OmeTiffWriter::~OmeTiffWriter() {
  try {
    close();
  } catch (const std::exception&) {
    // Reported by close() when the owner calls it; a destructor must not throw.
  }
}

void OmeTiffWriter::open_tiff(const char* mode) {
  messages_ = {};
  ::lseek(io_->fd, 0, SEEK_SET);  // libtiff reads the header from where the descriptor is
  TiffOptionsPtr o = tiff_options(&messages_);
  tif_ = TIFFClientOpenExt(opt_.path.c_str(), mode, io_.get(), Io::read, Io::write, Io::seek, Io::close, Io::size,
                           Io::map, Io::unmap, o.get());
  if (!tif_)
    throw RuntimeFailure(opt_.path + ": libtiff cannot open it for writing" +
                         (messages_.first_error.empty() ? "" : " (" + messages_.first_error + ")"));
}

uint64_t OmeTiffWriter::metadata_size(uint64_t planes, size_t more_xml) const {
  return ome_xml(header_, planes, "").size() + planes_xml_.size() + more_xml + 1;  // + the NUL
}

void OmeTiffWriter::grow_reserve(uint64_t need) {
  const uint64_t bytes = std::max({need + need / 2, 2 * reserve_bytes_, kFirstReserve});
  const uint64_t at = (good_end_ + 1) & ~uint64_t(1);
  const std::string spaces(size_t(bytes), ' ');
  write_at(io_->fd, at, spaces.data(), spaces.size(), opt_.path);
  reserve_at_ = at;
  reserve_bytes_ = bytes;
  good_end_ = at + bytes;
}

void OmeTiffWriter::switch_to_bigtiff() {
  TIFFClose(tif_);
  tif_ = nullptr;
  last_ifd_ = convert_to_bigtiff(io_->fd, opt_.path);
  first_ifd_ = read_tiff_header(io_->fd, opt_.path).first_ifd;
  big_ = true;
  good_end_ = Io::size(io_.get());
  open_tiff("a");
}

void OmeTiffWriter::write_page(const cv::Mat& image) {
  const uint32_t w = uint32_t(image.cols), h = uint32_t(image.rows);
  TIFFSetField(tif_, TIFFTAG_IMAGEWIDTH, w);
  TIFFSetField(tif_, TIFFTAG_IMAGELENGTH, h);
  TIFFSetField(tif_, TIFFTAG_BITSPERSAMPLE, 8);
  TIFFSetField(tif_, TIFFTAG_SAMPLESPERPIXEL, 1);
  TIFFSetField(tif_, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
  TIFFSetField(tif_, TIFFTAG_COMPRESSION, COMPRESSION_NONE);
  TIFFSetField(tif_, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
  TIFFSetField(tif_, TIFFTAG_ROWSPERSTRIP, h);
  TIFFSetField(tif_, TIFFTAG_SOFTWARE, "multiscope");
  if (planes_ == 0) TIFFSetField(tif_, TIFFTAG_IMAGEDESCRIPTION, kPlaceholder);
  const tmsize_t n = tmsize_t(w) * tmsize_t(h);
  // Uncompressed 8-bit data is written as it is: libtiff does not change the buffer.
  if (TIFFWriteEncodedStrip(tif_, 0, const_cast<uchar*>(image.ptr()), n) != n || !TIFFWriteDirectory(tif_))
    throw RuntimeFailure("libtiff");
  // Where the page's directory went: the header's first, or the previous page's next.
  const TiffHeader hd = read_tiff_header(io_->fd, opt_.path);
  const uint64_t ifd = planes_ == 0 ? hd.first_ifd : read_ifd(io_->fd, hd, last_ifd_, opt_.path).next;
  if (ifd == 0) throw RuntimeFailure("the page's directory is not linked");
  if (planes_ == 0) first_ifd_ = ifd;
  last_ifd_ = ifd;
  good_end_ = Io::size(io_.get());
}

void OmeTiffWriter::write(const cv::Mat& image, const OmePlane& plane) {
  if (closed_) throw RuntimeFailure(opt_.path + ": the recording is closed");
  if (image.type() != CV_8UC1 || image.size() != opt_.size_px)
    throw InputError(opt_.path + ": a frame of " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                     " type " + std::to_string(image.type()) + " for a recording of 8-bit " +
                     std::to_string(opt_.size_px.width) + "x" + std::to_string(opt_.size_px.height));
  const cv::Mat img = image.isContinuous() ? image : image.clone();
  const std::string xml = ome_plane_xml(plane, planes_);
  try {
    const uint64_t need = metadata_size(planes_ + 1, xml.size());
    if (need > reserve_bytes_) grow_reserve(need);
    if (!big_ && good_end_ + uint64_t(img.total()) + kPageOverhead > opt_.bigtiff_threshold_bytes) switch_to_bigtiff();
    write_page(img);
  } catch (const RuntimeFailure& e) {
    fail(e.what());
  }
  planes_xml_ += xml;
  ++planes_;
}

void OmeTiffWriter::write_metadata() {
  const std::string xml = ome_xml(header_, planes_, planes_xml_);
  if (xml.size() + 1 > reserve_bytes_) throw RuntimeFailure(opt_.path + ": the metadata outgrew its reserved space");
  write_at(io_->fd, reserve_at_, xml.c_str(), xml.size() + 1, opt_.path);
  const TiffHeader h = read_tiff_header(io_->fd, opt_.path);
  const Ifd first = read_ifd(io_->fd, h, first_ifd_, opt_.path);
  for (const IfdEntry& e : first.entries)
    if (e.tag == kImageDescription) return set_entry_data(io_->fd, h, e, xml.size() + 1, reserve_at_, opt_.path);
  throw RuntimeFailure(opt_.path + ": the first page has no ImageDescription");
}

void OmeTiffWriter::fail(const std::string& what) {
  const int err = io_->error;
  const std::string why = err ? describe_errno(err) + " (" + std::strerror(err) + ")"
                              : (messages_.first_error.empty() ? what : messages_.first_error);
  io_->failed = true;
  if (tif_) TIFFClose(tif_);
  tif_ = nullptr;
  closed_ = true;
  std::string saved;
  try {
    // Back to the last whole page: cut what came after it, end the chain there.
    if (::ftruncate(io_->fd, off_t(good_end_)) != 0)
      throw RuntimeFailure(opt_.path + ": cannot cut the file back (" + std::strerror(errno) + ")");
    if (planes_ > 0) {
      const TiffHeader h = read_tiff_header(io_->fd, opt_.path);
      set_next_ifd(io_->fd, h, read_ifd(io_->fd, h, last_ifd_, opt_.path), 0, opt_.path);
      write_metadata();
      saved = "; the " + std::to_string(planes_) + " frames before it are closed and readable";
    } else {
      ::unlink(opt_.path.c_str());
      saved = "; no frame had been written, the file is removed";
    }
  } catch (const RuntimeFailure& e) {
    saved = "; closing what was written failed too: " + std::string(e.what());
  }
  ::close(io_->fd);
  io_->fd = -1;
  throw RuntimeFailure(opt_.path + ": cannot write frame " + std::to_string(planes_) + ": " + why + saved);
}

void OmeTiffWriter::close() {
  if (closed_) return;
  closed_ = true;
  // Every page is whole by now: libtiff's closing writes nothing we keep.
  if (tif_) TIFFClose(tif_);
  tif_ = nullptr;
  if (planes_ == 0) {
    ::close(io_->fd);
    io_->fd = -1;
    ::unlink(opt_.path.c_str());
    return;
  }
  try {
    write_metadata();
  } catch (...) {
    ::close(io_->fd);
    io_->fd = -1;
    throw;
  }
  const int r = ::close(io_->fd);
  io_->fd = -1;
  if (r != 0) throw RuntimeFailure(opt_.path + ": closing failed (" + std::strerror(errno) + ")");
}

}  // namespace multiscope::record
