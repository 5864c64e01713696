// The OME-TIFF writer and reader: pages and metadata come back exactly, the
// metadata's reserved space grows, the file turns BigTIFF past its threshold,
// and a file whose writing failed or was never closed stays readable.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/resource.h>

#include <cerrno>
#include <cstring>
#include <fstream>

#include "multiscope/common/error.h"
#include "multiscope/record/ome_tiff_reader.h"
#include "multiscope/record/ome_tiff_writer.h"
#include "record/record_test_util.h"

namespace multiscope::record {
namespace {

namespace fs = std::filesystem;
using testing::fresh_dir;
using testing::in_child;
using testing::same_plane;
using testing::test_frame;
using testing::test_plane;

OmeTiffWriterOptions options(const fs::path& path, cv::Size size = {64, 48}) {
  OmeTiffWriterOptions o;
  o.path = path.string();
  o.image_name = "high & <mighty>";
  o.size_px = size;
  o.physical_size_x_um = 1.0 / 3.0;
  o.physical_size_y_um = 0.3 + 1e-9;
  return o;
}

// Every page and plane of the file is frame / plane 0..n-1 of the test set.
void expect_recording(const fs::path& path, int n, cv::Size size = {64, 48}) {
  OmeTiffReader r(path.string());
  ASSERT_TRUE(r.has_ome_xml());
  EXPECT_EQ(r.pages(), uint64_t(n));
  const OmeImage& m = r.metadata();
  EXPECT_EQ(m.name, "high & <mighty>");
  EXPECT_EQ(m.size_px, size);
  EXPECT_EQ(m.physical_size_x_um, 1.0 / 3.0);
  EXPECT_EQ(m.physical_size_y_um, 0.3 + 1e-9);
  ASSERT_EQ(m.planes.size(), size_t(n));
  for (int i = 0; i < n; ++i) {
    EXPECT_TRUE(same_plane(m.planes[size_t(i)], test_plane(i))) << "plane " << i;
    const std::optional<cv::Mat> page = r.next();
    ASSERT_TRUE(page) << "page " << i;
    EXPECT_EQ(cv::norm(*page, test_frame(i, size), cv::NORM_INF), 0) << "page " << i;
  }
  EXPECT_FALSE(r.next());
}

TEST(OmeXml, NumbersComeBackExactly) {
  OmeImage im;
  im.name = "a\"b";
  im.size_px = {3, 2};
  im.physical_size_x_um = 0.1;
  std::string planes;
  for (int i = 0; i < 5; ++i) planes += ome_plane_xml(test_plane(i), uint64_t(i));
  const OmeImage back = parse_ome_xml(ome_xml(im, 5, planes), "test");
  EXPECT_EQ(back.name, "a\"b");
  EXPECT_EQ(back.physical_size_x_um, 0.1);
  EXPECT_FALSE(back.physical_size_y_um);
  ASSERT_EQ(back.planes.size(), 5u);
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(same_plane(back.planes[size_t(i)], test_plane(i)));
}

TEST(OmeXml, ConvertsOtherUnitsAndRejectsBadText) {
  const std::string xml =
      "<OME><Image Name='x'><Pixels SizeX='4' SizeY='2' SizeT='1' PhysicalSizeX='500' PhysicalSizeXUnit='nm'>"
      "<Plane TheT='0' DeltaT='250' DeltaTUnit='ms' PositionX='1' PositionXUnit='mm' PositionY='2'/>"
      "</Pixels></Image></OME>";
  const OmeImage im = parse_ome_xml(xml, "x");
  EXPECT_DOUBLE_EQ(*im.physical_size_x_um, 0.5);
  EXPECT_DOUBLE_EQ(im.planes[0].delta_t_s, 0.25);
  EXPECT_DOUBLE_EQ(im.planes[0].position_um->x, 1000);
  EXPECT_THROW(parse_ome_xml("<html/>", "x"), InputError);
  EXPECT_THROW(parse_ome_xml("<OME><Image><Pixels SizeX='a' SizeY='1' SizeT='1'/></Image></OME>", "x"), InputError);
  EXPECT_THROW(
      parse_ome_xml("<OME><Image><Pixels SizeX='1' SizeY='1' SizeT='1'><Plane TheT='3'/></Pixels></Image></OME>", "x"),
      InputError);
}

TEST(OmeTiff, PagesAndPlanesComeBackExactly) {
  const fs::path d = fresh_dir("roundtrip");
  {
    OmeTiffWriter w(options(d / "a.ome.tif"));
    for (int i = 0; i < 12; ++i) w.write(test_frame(i), test_plane(i));
    EXPECT_FALSE(w.bigtiff());
    w.close();
  }
  expect_recording(d / "a.ome.tif", 12);
  OmeTiffReader r((d / "a.ome.tif").string());
  EXPECT_FALSE(r.bigtiff());
  fs::remove_all(d);
}

TEST(OmeTiff, MetadataSpaceGrowsWithThePlanes) {
  const fs::path d = fresh_dir("reserve");
  const int n = 900;  // about 300 bytes of XML each: the first 64 KiB reserve grows several times
  {
    OmeTiffWriter w(options(d / "a.ome.tif", {8, 4}));
    for (int i = 0; i < n; ++i) w.write(test_frame(i, {8, 4}), test_plane(i));
  }  // closed by the destructor
  expect_recording(d / "a.ome.tif", n, {8, 4});
  fs::remove_all(d);
}

TEST(OmeTiff, TurnsBigTiffPastTheThresholdWithoutLosingAPage) {
  const fs::path d = fresh_dir("bigtiff");
  const cv::Size size(320, 240);  // 76.8 kB a page
  OmeTiffWriterOptions o = options(d / "a.ome.tif", size);
  o.bigtiff_threshold_bytes = 1 << 20;
  const int n = 30;  // 2.3 MB: past the threshold after about 12 pages
  {
    OmeTiffWriter w(o);
    int switched_at = -1;
    for (int i = 0; i < n; ++i) {
      w.write(test_frame(i, size), test_plane(i));
      if (w.bigtiff() && switched_at < 0) switched_at = i;
      if (!w.bigtiff()) {
        EXPECT_LE(w.bytes(), o.bigtiff_threshold_bytes);
      }
    }
    EXPECT_GT(switched_at, 5);
    EXPECT_LT(switched_at, 15);
    w.close();
  }
  expect_recording(d / "a.ome.tif", n, size);
  OmeTiffReader r((d / "a.ome.tif").string());
  EXPECT_TRUE(r.bigtiff());
  fs::remove_all(d);
}

TEST(OmeTiff, StartsBigTiffWhenTheFirstPageWouldNotFit) {
  const fs::path d = fresh_dir("bigtiff0");
  OmeTiffWriterOptions o = options(d / "a.ome.tif");
  o.bigtiff_threshold_bytes = 1000;
  {
    OmeTiffWriter w(o);
    EXPECT_TRUE(w.bigtiff());
    for (int i = 0; i < 3; ++i) w.write(test_frame(i), test_plane(i));
  }
  expect_recording(d / "a.ome.tif", 3);
  fs::remove_all(d);
}

TEST(OmeTiff, BadFramesAreInputErrorsAndAnEmptyFileGoes) {
  const fs::path d = fresh_dir("bad");
  {
    OmeTiffWriter w(options(d / "a.ome.tif"));
    EXPECT_THROW(w.write(test_frame(0, {10, 10}), test_plane(0)), InputError);
    cv::Mat colour(48, 64, CV_8UC3, cv::Scalar(1, 2, 3));
    EXPECT_THROW(w.write(colour, test_plane(0)), InputError);
    w.close();
  }
  EXPECT_FALSE(fs::exists(d / "a.ome.tif"));  // no page: no TIFF
  EXPECT_THROW(OmeTiffWriter(options(d / "missing" / "a.ome.tif")), RuntimeFailure);
  EXPECT_THROW(OmeTiffReader((d / "none.ome.tif").string()), InputError);
  std::ofstream((d / "text.ome.tif").string()) << "not a tiff";
  EXPECT_THROW(OmeTiffReader((d / "text.ome.tif").string()), InputError);
  fs::remove_all(d);
}

// A process limited to a file size (RLIMIT_FSIZE, as `ulimit -f` sets; root
// is bound by it too) meets the limit part-way through a page: the write is
// a RuntimeFailure and the pages before it are a closed, readable OME-TIFF.
TEST(OmeTiff, AFileSizeLimitClosesWhatWasWritten) {
  const fs::path d = fresh_dir("fsize");
  const fs::path path = d / "a.ome.tif";
  const fs::path message = d / "message.txt";
  const int code = in_child([&] {
    ::signal(SIGXFSZ, SIG_IGN);  // else the kernel kills the process at the limit
    OmeTiffWriter w(options(path, {320, 240}));
    const rlimit lim{600000, 600000};  // about 6 pages after the 64 KiB of metadata
    if (::setrlimit(RLIMIT_FSIZE, &lim) != 0) return 10;
    for (int i = 0; i < 100; ++i) {
      try {
        w.write(test_frame(i, {320, 240}), test_plane(i));
      } catch (const RuntimeFailure& e) {
        const rlimit off{RLIM_INFINITY, RLIM_INFINITY};
        ::setrlimit(RLIMIT_FSIZE, &off);
        std::ofstream(message) << e.what();
        return i == int(w.planes()) ? 0 : 11;
      }
    }
    return 12;  // the limit never came
  });
  ASSERT_EQ(code, 0);
  std::ifstream f(message);
  std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  std::cout << "[ figures  ] " << text << "\n";
  EXPECT_NE(text.find("size limit"), std::string::npos) << text;
  EXPECT_NE(text.find("closed and readable"), std::string::npos) << text;
  OmeTiffReader r(path.string());
  const int n = int(r.pages());
  EXPECT_GE(n, 4);
  EXPECT_LE(fs::file_size(path), 600000u);
  expect_recording(path, n, {320, 240});
  fs::remove_all(d);
}

// The same on a file system that is really full: a 1 MiB tmpfs. Mounting
// needs the right to (root with CAP_SYS_ADMIN); elsewhere the test says so and skips.
TEST(OmeTiff, AFullDiskClosesWhatWasWritten) {
  const fs::path d = fresh_dir("tmpfs");
  const fs::path mnt = d / "mnt";
  fs::create_directories(mnt);
  if (::mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=1m") != 0) {
    const std::string why = std::strerror(errno);
    fs::remove_all(d);
    GTEST_SKIP() << "cannot mount a small tmpfs here (" << why << "); the file-size limit test covers the path";
  }
  std::string text;
  int n = -1;
  {
    OmeTiffWriter w(options(mnt / "a.ome.tif", {320, 240}));
    for (int i = 0; i < 100 && text.empty(); ++i) {
      try {
        w.write(test_frame(i, {320, 240}), test_plane(i));
      } catch (const RuntimeFailure& e) {
        text = e.what();
        n = i;
      }
    }
  }
  std::cout << "[ figures  ] " << text << "\n";
  EXPECT_NE(text.find("disk is full"), std::string::npos) << text;
  EXPECT_GE(n, 4);
  expect_recording(mnt / "a.ome.tif", n, {320, 240});
  ::umount(mnt.c_str());
  fs::remove_all(d);
}

// A process that dies without closing leaves its pages readable as a TIFF
// (the metadata would have come at close).
TEST(OmeTiff, AFileNeverClosedKeepsItsPages) {
  const fs::path d = fresh_dir("crash");
  const fs::path path = d / "a.ome.tif";
  const int code = in_child([&] {
    auto* w = new OmeTiffWriter(options(path));  // never deleted: the process just ends
    for (int i = 0; i < 5; ++i) w->write(test_frame(i), test_plane(i));
    std::fflush(nullptr);
    ::_exit(0);
    return 0;
  });
  ASSERT_EQ(code, 0);
  OmeTiffReader r(path.string());
  EXPECT_FALSE(r.has_ome_xml());
  ASSERT_EQ(r.pages(), 5u);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(cv::norm(*r.next(), test_frame(i), cv::NORM_INF), 0);
  fs::remove_all(d);
}

// Found by fuzz_ome_tiff in CI's 30 s: a page whose header claims 63992 x
// 65286 pixels made the reader allocate 4 GB before reading a strip.
TEST(OmeTiff, FuzzFoundAHugePageIsAnInputErrorBeforeAnyAllocation) {
  const std::string hex =
      "49492a004000000000254a6f94b9de030b30557a9fc4e90e163b6085aacff41921466b90b5daff242c51769bc0e50a2f"
      "375c81a6cbf0153a61207061676500000a000001030001000000f8f90000010103000100000006ff0000020103000100"
      "0000080000000301030047000000000000000601030001000000010000000e0102000700000038000000110104000100"
      "000008000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000"
      "000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000015"
      "010300010000000100000016010300010000000600000017010400010000003000000000000000";
  const fs::path d = fresh_dir("huge-page");
  const fs::path path = d / "huge.ome.tif";
  {
    std::ofstream f(path, std::ios::binary);
    for (size_t i = 0; i + 1 < hex.size(); i += 2) f.put(char(std::stoi(hex.substr(i, 2), nullptr, 16)));
  }
  try {
    OmeTiffReader r(path.string());
    r.next();
    ADD_FAILURE() << "a page of 63992 x 65286 pixels was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("63992 x 65286 pixels"), std::string::npos) << e.what();
  }
  fs::remove_all(d);
}

}  // namespace
}  // namespace multiscope::record
