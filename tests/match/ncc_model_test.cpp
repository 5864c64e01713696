#include "multiscope/match/ncc_model.h"

#include <gtest/gtest.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <sstream>

#include "multiscope/common/error.h"
#include "multiscope/image/synthetic.h"
#include "multiscope/match/ncc_search.h"

namespace multiscope::match {
namespace {

namespace fs = std::filesystem;

// A fresh temporary directory per test, removed afterwards.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            ("multiscope_model_test_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary);
  f.write(bytes.data(), std::streamsize(bytes.size()));
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("NOT AN InputError: ") + e.what();
  }
  return "NO EXCEPTION";
}

// Runs deserialize in a child process, so that a hang fails the test instead
// of stalling it: the message of the InputError, or what else happened.
std::string deserialize_message(const std::string& bytes, const std::string& what, int timeout_s = 5) {
  int fds[2];
  if (pipe(fds) != 0) return "pipe failed";
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    const std::string msg = message_of([&] { NccModel::deserialize(bytes, what); });
    const ssize_t n = write(fds[1], msg.data(), msg.size());
    _exit(n == ssize_t(msg.size()) ? 0 : 1);
  }
  close(fds[1]);
  std::string out;
  char buf[512];
  for (int waited_ms = 0;;) {
    pollfd p{fds[0], POLLIN, 0};
    const int ready = poll(&p, 1, 100);
    if (ready > 0) {
      const ssize_t n = read(fds[0], buf, sizeof buf);
      if (n <= 0) break;
      out.append(buf, size_t(n));
      continue;
    }
    waited_ms += 100;
    if (waited_ms >= timeout_s * 1000) {
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
      close(fds[0]);
      return "HANG: no answer within " + std::to_string(timeout_s) + " s";
    }
  }
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (WIFSIGNALED(status)) return "CRASH: signal " + std::to_string(WTERMSIG(status));
  return out;
}

bool failed(const std::string& msg) {
  return msg.rfind("NOT AN InputError", 0) == 0 || msg == "NO EXCEPTION" || msg.rfind("HANG", 0) == 0 ||
         msg.rfind("CRASH", 0) == 0;
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

cv::Mat ellipse_mask(cv::Size s) {
  cv::Mat m(s, CV_8UC1, cv::Scalar(0));
  cv::ellipse(m, cv::Point(s.width / 2, s.height / 2), cv::Size(s.width * 2 / 5, s.height * 2 / 5), 0, 0, 360,
              cv::Scalar(255), cv::FILLED);
  return m;
}

// A scene with three rotated instances of a masked model, and the model.
struct Fixture {
  cv::Mat scene, model_img, mask;
  NccModel model;
};
Fixture make_fixture() {
  Fixture f;
  const cv::Mat tex = image::random_texture({600, 600}, 3, 2.5);
  f.model_img = tex(cv::Rect(270, 270, 60, 54)).clone();
  f.mask = ellipse_mask(f.model_img.size());
  f.scene = image::random_texture({300, 260}, 4, 2.5);
  struct Pose {
    double x, y, a;
  };
  for (const Pose p : {Pose{70.0, 70.0, 20.0}, Pose{220.3, 80.6, -45.0}, Pose{150.0, 190.2, 100.0}}) {
    const double x = p.x, y = p.y, a = p.a;
    const cv::Mat placed = image::place(tex, f.scene.size(), 299.5, 296.5, x, y, a);
    cv::Mat m(f.scene.size(), CV_8UC1, cv::Scalar(0));
    cv::circle(m, cv::Point(int(x), int(y)), 36, cv::Scalar(255), cv::FILLED);
    placed.copyTo(f.scene, m);
  }
  ModelOptions mo;
  mo.angles = {-180, 180};
  f.model = NccModel::create(f.model_img, f.mask, mo);
  return f;
}

SearchOptions search_opts() {
  SearchOptions so;
  so.angles = {-180, 180};
  so.max_results = 5;
  so.min_score = 60;
  return so;
}

void expect_same_matches(const std::vector<Match>& a, const std::vector<Match>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_NEAR(a[i].x, b[i].x, 1e-9) << i;
    EXPECT_NEAR(a[i].y, b[i].y, 1e-9) << i;
    EXPECT_NEAR(a[i].angle_deg, b[i].angle_deg, 1e-9) << i;
    EXPECT_NEAR(a[i].r, b[i].r, 1e-12) << i;
    EXPECT_NEAR(a[i].score, b[i].score, 1e-9) << i;
  }
}

// ---------------------------------------------------------------------------
// Creation.

TEST(NccModel, KeepsSizeGreyImageAndBinaryMask) {
  const cv::Mat img = image::random_texture({50, 37}, 1, 2.0);
  cv::Mat mask = ellipse_mask(img.size()) / 255 * 3;  // 0 / 3
  const NccModel m = NccModel::create(img, mask);
  EXPECT_EQ(m.width(), 50);
  EXPECT_EQ(m.height(), 37);
  EXPECT_EQ(cv::norm(m.image(), img, cv::NORM_INF), 0.0);
  ASSERT_EQ(m.mask().type(), CV_8UC1);
  cv::Mat expect = ellipse_mask(img.size());
  EXPECT_EQ(cv::norm(m.mask(), expect, cv::NORM_INF), 0.0);  // non-zero = 255
  const NccModel all = NccModel::create(img);
  EXPECT_EQ(cv::countNonZero(all.mask()), 50 * 37);
  EXPECT_GE(all.top_level(), 1);
  // Level 0 centre is (w-1)/2, (h-1)/2.
  EXPECT_DOUBLE_EQ(all.level(0).center_x, 24.5);
  EXPECT_DOUBLE_EQ(all.level(0).center_y, 18.0);
}

TEST(NccModel, ColourAndSixteenBitModelsAreConverted) {
  const cv::Mat img = image::random_texture({40, 40}, 2, 2.0);
  cv::Mat bgr, img16;
  cv::cvtColor(img, bgr, cv::COLOR_GRAY2BGR);
  img.convertTo(img16, CV_16U, 257.0);
  EXPECT_EQ(cv::norm(NccModel::create(bgr).image(), img, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(NccModel::create(img16).image(), img, cv::NORM_INF), 0.0);
}

TEST(NccModel, FlatModelThrows) {
  EXPECT_THROW(NccModel::create(cv::Mat(32, 32, CV_8UC1, cv::Scalar(100))), InputError);
  // Flat where the mask is, whatever lies outside it.
  cv::Mat img(32, 32, CV_8UC1, cv::Scalar(100));
  img(cv::Rect(0, 0, 32, 4)) = 200;
  cv::Mat mask(32, 32, CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(0, 8, 32, 24)) = 255;
  EXPECT_THROW(NccModel::create(img, mask), InputError);
  const std::string msg = message_of([&] { NccModel::create(cv::Mat(32, 32, CV_8UC1, cv::Scalar(7))); });
  EXPECT_TRUE(contains(msg, "flat")) << msg;
}

TEST(NccModel, BadModelOrMaskThrows) {
  const cv::Mat img = image::random_texture({40, 30}, 5, 2.0);
  EXPECT_THROW(NccModel::create(cv::Mat()), InputError);
  EXPECT_THROW(NccModel::create(img, cv::Mat(30, 40, CV_8UC1, cv::Scalar(0))), InputError);  // empty mask
  EXPECT_THROW(NccModel::create(img, cv::Mat(30, 41, CV_8UC1, cv::Scalar(255))), InputError);
  EXPECT_THROW(NccModel::create(img, cv::Mat(31, 40, CV_8UC1, cv::Scalar(255))), InputError);
  const std::string msg = message_of([&] { NccModel::create(img, cv::Mat(29, 40, CV_8UC1, cv::Scalar(255))); });
  EXPECT_TRUE(contains(msg, "mask")) << msg;
  EXPECT_THROW(NccModel::create(cv::Mat(2, 2, CV_8UC1, cv::Scalar(1))), InputError);  // too small / flat
}

TEST(NccModel, BadOptionsThrow) {
  const cv::Mat img = image::random_texture({64, 64}, 6, 2.0);
  ModelOptions o;
  o.angles = {10, 5};
  EXPECT_THROW(NccModel::create(img, {}, o), InputError);
  o.angles = {0, 400};
  EXPECT_THROW(NccModel::create(img, {}, o), InputError);
  o.angles = {std::numeric_limits<double>::quiet_NaN(), 0};
  EXPECT_THROW(NccModel::create(img, {}, o), InputError);
  o.angles = {};
  o.max_level = -2;
  EXPECT_THROW(NccModel::create(img, {}, o), InputError);
  o.max_level = 20;  // far coarser than a 64x64 model has
  EXPECT_THROW(NccModel::create(img, {}, o), InputError);
  o.max_level = 2;
  EXPECT_EQ(NccModel::create(img, {}, o).top_level(), 2);
}

// ---------------------------------------------------------------------------
// Model files.

TEST(NccModelFile, SerializeRoundTripFindsTheSameMatches) {
  const Fixture f = make_fixture();
  const auto ref = find_matches(f.model, f.scene, search_opts());
  ASSERT_EQ(ref.size(), 3u);
  const NccModel back = NccModel::deserialize(f.model.serialize());
  EXPECT_EQ(back.width(), f.model.width());
  EXPECT_EQ(back.height(), f.model.height());
  EXPECT_EQ(back.top_level(), f.model.top_level());
  EXPECT_EQ(back.options().angles.min_deg, -180);
  EXPECT_EQ(back.options().angles.max_deg, 180);
  EXPECT_EQ(cv::norm(back.image(), f.model.image(), cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(back.mask(), f.model.mask(), cv::NORM_INF), 0.0);
  expect_same_matches(find_matches(back, f.scene, search_opts()), ref);
}

TEST(NccModelFile, SaveLoadFindsTheSameMatches) {
  TempDir dir;
  const Fixture f = make_fixture();
  const std::string path = dir.file("model.msm");
  f.model.save(path);
  EXPECT_TRUE(NccModel::looks_like_model_file(path));
  const NccModel back = NccModel::load(path);
  const auto ref = find_matches(f.model, f.scene, search_opts());
  ASSERT_EQ(ref.size(), 3u);
  expect_same_matches(find_matches(back, f.scene, search_opts()), ref);
  // Non-default options survive too.
  ModelOptions o;
  o.angles = {-12.5, 30.25};
  o.max_level = 1;
  const NccModel m2 = NccModel::create(f.model_img, {}, o);
  m2.save(path);
  const NccModel b2 = NccModel::load(path);
  EXPECT_EQ(b2.options().angles.min_deg, -12.5);
  EXPECT_EQ(b2.options().angles.max_deg, 30.25);
  EXPECT_EQ(b2.options().max_level, 1);
  EXPECT_EQ(b2.top_level(), 1);
}

TEST(NccModelFile, ImageIsNotAModelFile) {
  TempDir dir;
  const std::string png = dir.file("model.png");
  ASSERT_TRUE(cv::imwrite(png, image::random_texture({32, 32}, 7, 2.0)));
  EXPECT_FALSE(NccModel::looks_like_model_file(png));
  EXPECT_FALSE(NccModel::looks_like_model_file(dir.file("missing")));
  const std::string msg = message_of([&] { NccModel::load(png); });
  EXPECT_TRUE(contains(msg, png)) << msg;
}

TEST(NccModelFile, MissingFileThrows) {
  TempDir dir;
  const std::string path = dir.file("nope.msm");
  const std::string msg = message_of([&] { NccModel::load(path); });
  EXPECT_TRUE(contains(msg, path)) << msg;
  EXPECT_FALSE(contains(msg, "NOT AN InputError") || contains(msg, "NO EXCEPTION")) << msg;
}

TEST(NccModelFile, SaveToUnwritablePathThrows) {
  TempDir dir;
  const Fixture f = make_fixture();
  EXPECT_THROW(f.model.save(dir.file("no/such/dir/model.msm")), InputError);
}

// Corrupt or foreign bytes throw InputError (never crash, never another
// exception) with a message naming the file.
TEST(NccModelFile, CorruptBytesThrowInputError) {
  const Fixture f = make_fixture();
  const std::string good = f.model.serialize();
  std::mt19937 rng(1);
  std::vector<std::pair<std::string, std::string>> cases;
  cases.emplace_back("empty", "");
  std::string random(4096, '\0');
  for (char& c : random) c = char(rng() & 255);
  cases.emplace_back("random bytes", random);
  std::string random_text(2000, ' ');
  for (char& c : random_text) c = char('!' + rng() % 90);
  cases.emplace_back("random text", random_text);
  for (size_t cut : {size_t(1), size_t(40), good.size() / 3, good.size() / 2, good.size() - 40, good.size() - 2})
    cases.emplace_back("truncated to " + std::to_string(cut), good.substr(0, cut));
  cases.emplace_back("foreign json", R"({"format": "something-else", "version": 1})");
  cases.emplace_back("json without format", R"({"hello": [1, 2, 3]})");
  for (const char* key : {"image", "mask", "format"}) {
    nlohmann::json j = nlohmann::json::parse(good);
    j.erase(key);
    cases.emplace_back(std::string("no ") + key, j.dump(1));
  }
  {
    // The pixels of a model of another size than the header says.
    nlohmann::json j = nlohmann::json::parse(good);
    j["width"] = j["width"].get<int>() + 1;
    cases.emplace_back("width does not fit the pixels", j.dump(1));
  }
  for (const auto& [name, bytes] : cases) {
    const std::string msg = deserialize_message(bytes, "corrupt.msm");
    EXPECT_FALSE(failed(msg)) << name << ": " << msg;
    EXPECT_TRUE(contains(msg, "corrupt.msm")) << name << ": " << msg;
  }
}

// The serialized model with the text of one pixel field (the base64 string of
// "image" or "mask", or its "data" member) changed at `offset` (counted after
// any "$base64$" prefix). The file is JSON; only the payload is touched.
std::string with_damaged_payload(const std::string& good, const char* field, size_t offset, const std::string& text) {
  nlohmann::json j = nlohmann::json::parse(good);
  nlohmann::json& v = j[field].is_object() ? j[field]["data"] : j[field];
  std::string payload = v.get<std::string>();
  const size_t skip = payload.rfind("$base64$", 0) == 0 ? 8 : 0;
  EXPECT_GT(payload.size(), skip + offset + text.size()) << field;
  payload.replace(skip + offset, text.size(), text);
  v = payload;
  return j.dump(1);
}

// Characters outside the base64 alphabet in the pixel data are corruption, not
// pixels: at the start of a block (where a block header would sit) or inside.
TEST(NccModelFile, InvalidCharactersInPayloadThrowInputError) {
  const Fixture f = make_fixture();
  const std::string good = f.model.serialize();
  for (const char* field : {"image", "mask"})
    for (size_t offset : {size_t(0), size_t(100)}) {
      const std::string bytes = with_damaged_payload(good, field, offset, "!!!!????####@@@@");
      const std::string msg = deserialize_message(bytes, "corrupt.msm");
      EXPECT_FALSE(failed(msg)) << field << " damaged at " << offset << ": " << msg;
      EXPECT_TRUE(contains(msg, "corrupt.msm")) << field << " damaged at " << offset << ": " << msg;
    }
}

// Damage that stays within the base64 alphabet may go unnoticed (the pixels
// change), but must never hang, crash or escape as another exception.
TEST(NccModelFile, DamagedPayloadNeverHangsOrCrashes) {
  const Fixture f = make_fixture();
  const std::string good = f.model.serialize();
  for (const char* field : {"image", "mask"})
    for (size_t offset : {size_t(0), size_t(4), size_t(100)}) {
      const std::string bytes = with_damaged_payload(good, field, offset, "AAAAAAAAAAAAAAAA");
      const std::string msg = deserialize_message(bytes, "corrupt.msm");
      if (msg == "NO EXCEPTION") continue;  // loaded, with other pixels
      EXPECT_FALSE(failed(msg)) << field << " damaged at " << offset << ": " << msg;
      EXPECT_TRUE(contains(msg, "corrupt.msm")) << field << " damaged at " << offset << ": " << msg;
    }
}

TEST(NccModelFile, WrongVersionSaysSo) {
  const Fixture f = make_fixture();
  const std::string bytes = f.model.serialize();
  const nlohmann::json good = nlohmann::json::parse(bytes);
  ASSERT_TRUE(good.contains("version")) << bytes.substr(0, 200);
  for (const nlohmann::json& v : {nlohmann::json(2), nlohmann::json(0), nlohmann::json(99), nlohmann::json("1")}) {
    nlohmann::json edited = good;
    edited["version"] = v;
    const std::string msg = deserialize_message(edited.dump(1), "old.msm");
    EXPECT_FALSE(failed(msg)) << v << ": " << msg;
    EXPECT_TRUE(contains(msg, "old.msm")) << v << ": " << msg;
    EXPECT_TRUE(contains(msg, "version")) << v << ": " << msg;
  }
  // No version at all.
  nlohmann::json none = good;
  none.erase("version");
  const std::string msg = deserialize_message(none.dump(1), "old.msm");
  EXPECT_FALSE(failed(msg)) << msg;
  EXPECT_TRUE(contains(msg, "version")) << msg;
}

TEST(NccModelFile, CorruptFileOnDiskThrowsInputError) {
  TempDir dir;
  const Fixture f = make_fixture();
  const std::string good = f.model.serialize();
  const std::string path = dir.file("cut.msm");
  write_bytes(path, good.substr(0, good.size() / 2));
  const std::string msg = message_of([&] { NccModel::load(path); });
  EXPECT_FALSE(contains(msg, "NOT AN InputError") || contains(msg, "NO EXCEPTION")) << msg;
  EXPECT_TRUE(contains(msg, path)) << msg;
}

}  // namespace
}  // namespace multiscope::match
