#include "multiscope/record/tiff_layout.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "multiscope/common/error.h"

namespace multiscope::record {

namespace {

uint64_t le(const uint8_t* p, int n) {
  uint64_t v = 0;
  for (int i = n - 1; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
void put_le(uint8_t* p, uint64_t v, int n) {
  for (int i = 0; i < n; ++i) p[i] = uint8_t(v >> (8 * i));
}

void read_at(int fd, uint64_t offset, void* data, size_t n, const std::string& path) {
  size_t done = 0;
  while (done < n) {
    const ssize_t r = ::pread(fd, static_cast<char*>(data) + done, n - done, off_t(offset + done));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0)
      throw RuntimeFailure(path + ": cannot read the TIFF structure at byte " + std::to_string(offset + done) + " (" +
                           (r < 0 ? std::strerror(errno) : "the file ends") + ")");
    done += size_t(r);
  }
}

uint64_t file_size(int fd, const std::string& path) {
  struct stat st {};
  if (::fstat(fd, &st) != 0) throw RuntimeFailure(path + ": cannot stat (" + std::string(std::strerror(errno)) + ")");
  return uint64_t(st.st_size);
}

}  // namespace

int tiff_type_size(uint16_t type) {
  switch (type) {
    case 1:
    case 2:
    case 6:
    case 7:
      return 1;  // BYTE ASCII SBYTE UNDEFINED
    case 3:
    case 8:
      return 2;  // SHORT SSHORT
    case 4:
    case 9:
    case 11:
    case 13:
      return 4;  // LONG SLONG FLOAT IFD
    case 5:
    case 10:
    case 12:
    case 16:
    case 17:
    case 18:
      return 8;  // RATIONAL SRATIONAL DOUBLE LONG8 SLONG8 IFD8
    default:
      return 0;
  }
}

void write_at(int fd, uint64_t offset, const void* data, size_t n, const std::string& path) {
  size_t done = 0;
  while (done < n) {
    const ssize_t w = ::pwrite(fd, static_cast<const char*>(data) + done, n - done, off_t(offset + done));
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0)
      throw RuntimeFailure(path + ": cannot write at byte " + std::to_string(offset + done) + " (" +
                           (w < 0 ? std::strerror(errno) : "nothing written") + ")");
    done += size_t(w);
  }
}

TiffHeader read_tiff_header(int fd, const std::string& path) {
  uint8_t b[16];
  read_at(fd, 0, b, 8, path);
  if (b[0] != 'I' || b[1] != 'I') throw RuntimeFailure(path + ": not a little-endian TIFF");
  TiffHeader h;
  const uint64_t magic = le(b + 2, 2);
  if (magic == 42) {
    h.first_ifd = le(b + 4, 4);
  } else if (magic == 43) {
    read_at(fd, 8, b + 8, 8, path);
    if (le(b + 4, 2) != 8) throw RuntimeFailure(path + ": a BigTIFF with offsets that are not 8 bytes");
    h.big = true;
    h.first_ifd = le(b + 8, 8);
  } else {
    throw RuntimeFailure(path + ": not a TIFF (magic " + std::to_string(magic) + ")");
  }
  return h;
}

Ifd read_ifd(int fd, const TiffHeader& h, uint64_t offset, const std::string& path) {
  Ifd d;
  d.offset = offset;
  const int count_bytes = h.big ? 8 : 2, entry_bytes = h.big ? 20 : 12, off_bytes = h.big ? 8 : 4;
  uint8_t c[8];
  read_at(fd, offset, c, size_t(count_bytes), path);
  const uint64_t n = le(c, count_bytes);
  if (n == 0 || n > 4096) throw RuntimeFailure(path + ": a directory with " + std::to_string(n) + " entries");
  std::vector<uint8_t> raw(size_t(n) * size_t(entry_bytes) + size_t(off_bytes));
  read_at(fd, offset + uint64_t(count_bytes), raw.data(), raw.size(), path);
  for (uint64_t i = 0; i < n; ++i) {
    const uint8_t* p = raw.data() + i * uint64_t(entry_bytes);
    IfdEntry e;
    e.tag = uint16_t(le(p, 2));
    e.type = uint16_t(le(p + 2, 2));
    e.count = le(p + 4, off_bytes);
    std::memcpy(e.value.data(), p + 4 + off_bytes, size_t(off_bytes));
    e.at = offset + uint64_t(count_bytes) + i * uint64_t(entry_bytes);
    d.entries.push_back(e);
  }
  d.next_at = offset + uint64_t(count_bytes) + n * uint64_t(entry_bytes);
  d.next = le(raw.data() + n * uint64_t(entry_bytes), off_bytes);
  return d;
}

void set_next_ifd(int fd, const TiffHeader& h, const Ifd& ifd, uint64_t next, const std::string& path) {
  uint8_t b[8];
  put_le(b, next, h.big ? 8 : 4);
  write_at(fd, ifd.next_at, b, h.big ? 8 : 4, path);
}

void set_entry_data(int fd, const TiffHeader& h, const IfdEntry& e, uint64_t count, uint64_t offset,
                    const std::string& path) {
  const int n = h.big ? 8 : 4;
  if (!h.big && (count > UINT32_MAX || offset > UINT32_MAX))
    throw RuntimeFailure(path + ": the metadata lies beyond what a classic TIFF can point at");
  uint8_t b[16];
  put_le(b, count, n);
  put_le(b + n, offset, n);
  write_at(fd, e.at + 4, b, size_t(2 * n), path);
}

uint64_t convert_to_bigtiff(int fd, const std::string& path) {
  const TiffHeader h = read_tiff_header(fd, path);
  if (h.big) throw RuntimeFailure(path + ": already a BigTIFF");
  uint64_t end = file_size(fd, path);
  std::vector<uint64_t> new_offsets;
  std::vector<std::vector<uint8_t>> blocks;
  // Each directory as BigTIFF: values of up to 8 bytes move inline, longer
  // ones keep pointing where they are (below 4 GB, so the offsets fit).
  for (uint64_t off = h.first_ifd; off != 0;) {
    const Ifd d = read_ifd(fd, h, off, path);
    std::vector<uint8_t> b(8 + d.entries.size() * 20 + 8, 0);
    put_le(b.data(), d.entries.size(), 8);
    for (size_t i = 0; i < d.entries.size(); ++i) {
      const IfdEntry& e = d.entries[i];
      uint8_t* p = b.data() + 8 + i * 20;
      put_le(p, e.tag, 2);
      put_le(p + 2, e.type, 2);
      put_le(p + 4, e.count, 8);
      const uint64_t bytes = e.count * uint64_t(tiff_type_size(e.type));
      if (tiff_type_size(e.type) == 0) throw RuntimeFailure(path + ": a tag of unknown type " + std::to_string(e.type));
      if (bytes <= 4)
        std::memcpy(p + 12, e.value.data(), 4);
      else if (bytes <= 8)
        read_at(fd, le(e.value.data(), 4), p + 12, size_t(bytes), path);
      else
        put_le(p + 12, le(e.value.data(), 4), 8);
    }
    end = (end + 7) & ~uint64_t(7);
    new_offsets.push_back(end);
    end += b.size();
    blocks.push_back(std::move(b));
    off = d.next;
    if (new_offsets.size() > (uint64_t(1) << 24)) throw RuntimeFailure(path + ": the directory chain loops");
  }
  if (blocks.empty()) throw RuntimeFailure(path + ": no pages to convert");
  for (size_t i = 0; i < blocks.size(); ++i) {
    if (i + 1 < blocks.size()) put_le(blocks[i].data() + blocks[i].size() - 8, new_offsets[i + 1], 8);
    write_at(fd, new_offsets[i], blocks[i].data(), blocks[i].size(), path);
  }
  uint8_t header[16] = {'I', 'I', 43, 0, 8, 0, 0, 0};
  put_le(header + 8, new_offsets[0], 8);
  write_at(fd, 0, header, sizeof header, path);
  return new_offsets.back();
}

}  // namespace multiscope::record
