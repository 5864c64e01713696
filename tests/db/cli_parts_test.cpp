// multiscope parts add|list|show|remove|teach|init, run as a process.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/cli_runner.h"
#include "db_test_util.h"
#include "multiscope/db/parts_db.h"
#include "multiscope/db/sqlite.h"
#include "multiscope/db/teach_part.h"

namespace multiscope::db {
namespace {

using multiscope::testing::CliResult;
using nlohmann::json;

class PartsCli : public testing::ScratchDir {
 protected:
  CliResult run(std::vector<std::string> args) const {
    args.insert(args.begin(), "parts");
    args.push_back("--db");
    args.push_back(db_);
    return multiscope::testing::run_cli(args, dir_);
  }
  json run_json(std::vector<std::string> args) const {
    args.push_back("--json");
    const CliResult r = run(args);
    EXPECT_EQ(r.code, 0) << r.err;
    return json::parse(r.out);
  }
  // Exit 2, nothing on stdout, one stderr line containing `names`, and the
  // database file exactly as it was.
  void expect_refused(const std::vector<std::string>& args, const std::string& names) const {
    const std::string before = testing::read_bytes(db_);
    const CliResult r = run(args);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(r.out, "");
    EXPECT_EQ(multiscope::testing::count_lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(names), std::string::npos) << r.err;
    EXPECT_EQ(testing::read_bytes(db_), before) << "the database changed";
  }
  void SetUp() override {
    ScratchDir::SetUp();
    db_ = file("parts.sqlite");
  }
  std::string db_;
};

TEST_F(PartsCli, AddListShowRemove) {
  EXPECT_EQ(run({"add", "chip", "--size-um", "800,400", "--description", "a chip", "--grasp-um", "-100,20", "--notes",
                 "fragile"})
                .code,
            0);
  EXPECT_EQ(run_json({"add", "IC", "--size-um", "1200,600"})["added"], "IC");
  const json list = run_json({"list"});
  ASSERT_EQ(list["parts"].size(), 2u);
  EXPECT_EQ(list["parts"][0]["name"], "IC");
  EXPECT_EQ(list["parts"][1]["size_um"], json({800.0, 400.0}));
  const json show = run_json({"show", "chip"});
  EXPECT_EQ(show["description"], "a chip");
  EXPECT_EQ(show["grasp_um"], json({-100.0, 20.0}));
  EXPECT_EQ(show["notes"], "fragile");
  EXPECT_TRUE(show["views"].empty());
  const CliResult text = run({"show", "chip"});
  EXPECT_NE(text.out.find("800 x 400 um"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("not taught"), std::string::npos) << text.out;
  EXPECT_EQ(show["height_um"], nullptr);
  EXPECT_NE(text.out.find("heights: not set"), std::string::npos) << text.out;
  ASSERT_EQ(run({"add", "tall", "--size-um", "1200,600", "--height-um", "300", "--lead-height-um", "100",
                 "--lead-span-um", "760"})
                .code,
            0);
  const json tall = run_json({"show", "tall"});
  EXPECT_EQ(tall["height_um"], 300.0);
  EXPECT_EQ(tall["lead_height_um"], 100.0);
  EXPECT_EQ(tall["lead_span_um"], 760.0);
  EXPECT_EQ(run_json({"remove", "tall"})["removed"], "tall");
  EXPECT_EQ(run_json({"remove", "chip"})["removed"], "chip");
  EXPECT_EQ(run_json({"list"})["parts"].size(), 1u);
}

TEST_F(PartsCli, BadInputIsOneLineExit2AndChangesNothing) {
  ASSERT_EQ(run({"add", "IC", "--size-um", "1200,600"}).code, 0);
  expect_refused({"add", "IC", "--size-um", "10,10"}, "'IC'");
  expect_refused({"add", "flat", "--size-um", "10,0"}, "size");
  expect_refused({"add", "odd", "--size-um", "10"}, "--size-um");
  expect_refused({"remove", "ghost"}, "'ghost'");
  expect_refused({"add", "low", "--size-um", "1200,600", "--height-um", "300", "--lead-span-um", "500"}, "lead span");
  expect_refused({"add", "nohigh", "--size-um", "1200,600", "--lead-height-um", "50"}, "--height-um");
  expect_refused({"show", "ghost"}, "'ghost'");
  expect_refused({"teach", "ghost", "--view", "0", "--roi", "10,10,50,50", "--sim"}, "'ghost'");
  expect_refused({"teach", "IC", "--view", "0", "--roi", "10,10,50", "--sim"}, "--roi");
  expect_refused({"teach", "IC", "--view", "0", "--roi", "600,400,100,100", "--sim"}, "outside view low");
  expect_refused({"teach", "IC", "--view", "top", "--roi", "10,10,50,50", "--sim"}, "--view");
  expect_refused({"teach", "IC", "--view", "0", "--roi", "10,10,50,50"}, "--sim");
  expect_refused({"teach", "IC", "--view", "0", "--roi", "10,10,50,50", "--image", file("none.png"), "--image",
                  file("none.png"), "--image", file("none.png")},
                 "none.png");
  EXPECT_EQ(run_json({"list"})["parts"].size(), 1u);
}

TEST_F(PartsCli, ACorruptOrForeignFileIsOneLineExit2) {
  testing::write_bytes(db_, "not a database at all, just text\n" + std::string(3000, '.'));
  for (const auto& args : std::vector<std::vector<std::string>>{{"list"}, {"add", "x", "--size-um", "1,1"}})
    expect_refused(args, db_);
  std::filesystem::remove(db_);
  {
    sqlite::Connection c(db_, sqlite::Connection::Mode::read_write_create);
    c.exec("CREATE TABLE t (x)");
  }
  expect_refused({"list"}, "another application");
  std::filesystem::remove(db_);
  const CliResult missing = run({"list"});
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.err.find("no such parts database"), std::string::npos) << missing.err;
  EXPECT_FALSE(std::filesystem::exists(db_));
}

// Teaching through the real binary, from the simulator and from image files;
// the stored models then find the part on a fresh render in every view.
TEST_F(PartsCli, TeachFromTheSimulatorAndFromImages) {
  ASSERT_EQ(run({"add", "IC", "--size-um", "1200,600"}).code, 0);
  // The IC at the origin: 250 x 158 px of body and leads in the high zoom.
  const json taught =
      run_json({"teach", "IC", "--rig", "paper", "--view", "high", "--roi", "190,160,260,160", "--sim"});
  EXPECT_EQ(taught["from_view"], "high");
  ASSERT_EQ(taught["views"].size(), 3u);
  EXPECT_EQ(taught["views"][0]["zoom"], 1.0);
  const json show = run_json({"show", "IC"});
  ASSERT_EQ(show["views"].size(), 3u);
  EXPECT_EQ(show["views"][2]["model_size_px"], json({260, 162}));

  const sim::MicroscopeSimulator sim(sim::optics_preset("paper"), sim::default_scene(1));
  auto check = [&](const std::string& what) {
    const Part p = PartsDb::open(db_, PartsDb::Access::read_only).get("IC");
    const track::TargetModel t = to_target_model(p, sim.true_views());
    const cv::Point2d stage(-350, 210);
    const auto frames = sim.render(stage, 4);
    const sim::FrameTruth truth = sim.truth(stage, 4);
    for (size_t v = 0; v < 3; ++v) {
      ASSERT_TRUE(t.per_view[v]) << what << ", view " << v;
      const auto m = testing::best_match(*t.per_view[v], frames[v]);
      ASSERT_TRUE(m) << what << ", view " << v;
      const cv::Point2d c = testing::part_center(*m, t.center_offset_px[v]);
      EXPECT_LT(cv::norm(c - truth.objects[0].views[v].center_px), 0.5) << what << ", view " << v << ": " << c;
    }
  };
  check("taught with --sim in the high zoom");

  // The same frames as files; now the ROI is in the low zoom (84 x 54 px).
  std::vector<std::string> args = {"teach", "IC", "--view", "0", "--roi", "278,213,84,54"};
  const auto frames = sim.render({0, 0}, 0);
  for (size_t v = 0; v < frames.size(); ++v) {
    const std::string path = file("view" + std::to_string(v) + ".png");
    ASSERT_TRUE(cv::imwrite(path, frames[v]));
    args.insert(args.end(), {"--image", path});
  }
  const json from_images = run_json(args);
  EXPECT_EQ(from_images["from_view"], "low");
  ASSERT_EQ(from_images["views"].size(), 3u);
  check("taught from images in the low zoom");
  expect_refused({"teach", "IC", "--view", "0", "--roi", "278,213,84,54", "--image", file("view0.png")}, "--image");
}

TEST_F(PartsCli, InitCreatesTheDemoIcOnce) {
  const json first = run_json({"init", "--rig", "paper"});
  EXPECT_EQ(first["added"], true);
  EXPECT_EQ(run_json({"init"})["added"], false);
  const json list = run_json({"list"});
  ASSERT_EQ(list["parts"].size(), 1u);
  EXPECT_EQ(list["parts"][0]["name"], "IC");
  EXPECT_EQ(list["parts"][0]["zooms"], json({1.0, 1.5, 3.0}));
}

}  // namespace
}  // namespace multiscope::db
