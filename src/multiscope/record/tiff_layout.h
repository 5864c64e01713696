#pragma once
// The few places where the recorder touches a TIFF's structure itself, on a
// little-endian file that libtiff wrote: reading the header and the chain of
// directories (IFDs), cutting the chain after a page, pointing the first
// page's ImageDescription at the OME-XML written at close, and turning a
// classic TIFF into a BigTIFF in place (new directories at the end that
// point at the same pixel data, and a 16-byte header). Everything else,
// pages and their directories, goes through libtiff.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace multiscope::record {

struct TiffHeader {
  bool big = false;  // BigTIFF (8-byte offsets)
  uint64_t first_ifd = 0;
};

struct IfdEntry {
  uint16_t tag = 0, type = 0;
  uint64_t count = 0;
  std::array<uint8_t, 8> value{};  // inline value or (little-endian) offset, as stored
  uint64_t at = 0;                 // file offset of the entry
};

struct Ifd {
  uint64_t offset = 0;
  std::vector<IfdEntry> entries;
  uint64_t next = 0;
  uint64_t next_at = 0;  // file offset of the next-IFD field
};

// RuntimeFailure naming `path` on a read that fails or comes short, or a
// structure that is not a little-endian TIFF.
TiffHeader read_tiff_header(int fd, const std::string& path);
Ifd read_ifd(int fd, const TiffHeader& h, uint64_t offset, const std::string& path);

// In-place writes (the file does not grow): RuntimeFailure naming `path`.
void write_at(int fd, uint64_t offset, const void* data, size_t n, const std::string& path);
void set_next_ifd(int fd, const TiffHeader& h, const Ifd& ifd, uint64_t next, const std::string& path);
// Points an ASCII entry at `count` bytes stored at `offset`.
void set_entry_data(int fd, const TiffHeader& h, const IfdEntry& e, uint64_t count, uint64_t offset,
                    const std::string& path);

// Rewrites the classic TIFF's directories as BigTIFF ones appended at the
// end (pixel data stays where it is) and writes the BigTIFF header over the
// first 16 bytes, which must hold nothing but the classic header. Returns
// the offset of the last new directory. RuntimeFailure when a write fails
// (the file is then unchanged up to its old end: the header is written last).
uint64_t convert_to_bigtiff(int fd, const std::string& path);

// Bytes of one value of a TIFF field type (0 for an unknown type).
int tiff_type_size(uint16_t type);

}  // namespace multiscope::record
