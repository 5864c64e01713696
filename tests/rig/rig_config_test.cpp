#include "multiscope/rig/rig_config.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "multiscope/common/error.h"

namespace multiscope::rig {
namespace {

std::string error_of(const std::string& text) {
  try {
    rig_from_json_text(text, "rig.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(RigConfig, PaperPresetHasThePapersViews) {
  const RigConfig rig = rig_preset("paper");
  ASSERT_EQ(rig.cameras.size(), 3u);
  EXPECT_DOUBLE_EQ(rig.cameras[0].geometry.zoom, 1.0);
  EXPECT_DOUBLE_EQ(rig.cameras[1].geometry.zoom, 1.5);
  EXPECT_DOUBLE_EQ(rig.cameras[2].geometry.zoom, 3.0);
  EXPECT_NEAR(rig.cameras[0].geometry.um_per_px(), 14.39, 1e-12);
  EXPECT_NEAR(rig.cameras[2].geometry.um_per_px(), 14.39 / 3, 1e-12);
  EXPECT_EQ(rig.reference_camera(), 2);
  EXPECT_EQ(rig.cameras[1].pipeline, "");
  // The realistic rig carries the paper's black and white references.
  EXPECT_EQ(rig_preset("realistic").cameras[1].pipeline, "levels:black=30,white=150|notch:auto,spread=0.6|open:3");
  EXPECT_EQ(rig_preset("realistic").cameras[2].pipeline, "levels:black=30,white=110|notch:auto,spread=0.6|open:3");
  EXPECT_DOUBLE_EQ(rig.stage.x_max_um - rig.stage.x_min_um, 5000);
  EXPECT_DOUBLE_EQ(rig.stage.max_speed_um_s, 1000);
}

TEST(RigConfig, JsonRoundTripKeepsEverything) {
  RigConfig rig = rig_preset("realistic");
  rig.cameras[0].geometry =
      geometry::ViewGeometry::from_parameters("low", 1.0, {640, 480}, 14.41, 0.37, {322.5, 236.75});
  rig.cameras[0].calibrated = true;
  rig.parts_db = "lab/parts.sqlite";
  const RigConfig back = rig_from_json_text(rig_to_json_text(rig), "x");
  ASSERT_EQ(back.cameras.size(), 3u);
  for (int i = 0; i < 2; ++i)
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(back.cameras[0].geometry.px_from_um(i, k), rig.cameras[0].geometry.px_from_um(i, k), 1e-12);
  EXPECT_TRUE(back.cameras[0].calibrated);
  EXPECT_EQ(back.cameras[2].pipeline, rig.cameras[2].pipeline);
  EXPECT_EQ(back.parts_db, "lab/parts.sqlite");
  EXPECT_EQ(back.simulator, "realistic");
  EXPECT_EQ(back.manipulator_driver, "sim");
  EXPECT_DOUBLE_EQ(back.manipulator.z_max_um, 3000);
  EXPECT_DOUBLE_EQ(back.mount_z_origin_um, -1000);
  ASSERT_EQ(back.sites.size(), 2u);
  EXPECT_EQ(back.site("socket-B").angle_deg, 90);
  EXPECT_EQ(back.site("socket-A").x_um, -1500);
}

TEST(RigConfig, SitesAndTheMountReadBackAndAnUnknownSiteNamesTheRigsSites) {
  RigConfig rig = rig_preset("paper");
  rig.sites = {{"tray-1", 100, -200, 45}};
  rig.mount_z_origin_um = -987.5;
  rig.mount_origin_um = {12, -3};
  const RigConfig back = rig_from_json_text(rig_to_json_text(rig), "x");
  ASSERT_EQ(back.sites.size(), 1u);
  EXPECT_EQ(back.sites[0].name, "tray-1");
  EXPECT_EQ(back.sites[0].y_um, -200);
  EXPECT_EQ(back.sites[0].angle_deg, 45);
  EXPECT_DOUBLE_EQ(back.mount_z_origin_um, -987.5);
  EXPECT_EQ(back.mount_origin_um, cv::Point2d(12, -3));
  try {
    back.site("socket-A");
    ADD_FAILURE() << "an unknown site was found";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("site 'socket-A': the rig has tray-1"), std::string::npos) << e.what();
  }
  rig.sites.clear();
  EXPECT_THROW(rig_from_json_text(rig_to_json_text(rig), "x").site("any"), InputError);
}

TEST(RigConfig, UnknownKeysAndBadValuesNameTheKey) {
  nlohmann::json j = nlohmann::json::parse(rig_to_json_text(rig_preset("paper")));
  auto with = [&](auto edit) {
    nlohmann::json k = j;
    edit(k);
    return error_of(k.dump());
  };
  EXPECT_NE(with([](auto& k) { k["colour"] = 1; }).find("unknown key 'colour'"), std::string::npos);
  EXPECT_NE(with([](auto& k) { k["cameras"][1]["geometry"]["um_per_pix"] = 9.6; }).find("cameras[1].geometry"),
            std::string::npos);
  EXPECT_NE(with([](auto& k) { k["cameras"][0]["zoom"] = -1; }).find("cameras[0].zoom"), std::string::npos);
  EXPECT_NE(with([](auto& k) { k["cameras"][0]["zoom"] = "big"; }).find("cameras[0].zoom"), std::string::npos);
  EXPECT_NE(with([](auto& k) { k["cameras"][2]["source"] = "usb"; }).find("cameras[2].source"), std::string::npos);
  EXPECT_NE(with([](auto& k) { k["stage"]["x_um"] = {5, 1}; }).find("stage.x_um"), std::string::npos);
  EXPECT_NE(with([](auto& k) { k["stage"]["max_speed_um_s"] = 0; }).find("max_speed_um_s"), std::string::npos);
  EXPECT_NE(with([](auto& k) { k["version"] = 7; }).find("version"), std::string::npos);
  EXPECT_NE(with([](auto& k) { k["manipulator"]["driver"] = "robot"; }).find("manipulator.driver: unknown"),
            std::string::npos);
  EXPECT_NE(with([](auto& k) { k["manipulator"]["z_um"] = {3000, 0}; }).find("manipulator.z_um"), std::string::npos);
  EXPECT_NE(with([](auto& k) { k["manipulator"]["reach"] = 1; }).find("manipulator"), std::string::npos);
  EXPECT_NE(with([](auto& k) { k["manipulator"]["mount_z_origin_um"] = "low"; }).find("manipulator.mount_z_origin_um"),
            std::string::npos);
  EXPECT_NE(with([](auto& k) { k["sites"] = 3; }).find("sites: expected a list"), std::string::npos);
  EXPECT_NE(with([](auto& k) { k["sites"][0].erase("name"); }).find("sites[0].name: missing"), std::string::npos);
  EXPECT_NE(with([](auto& k) { k["sites"][1]["name"] = "socket-A"; }).find("sites[1].name: 'socket-A' is used twice"),
            std::string::npos);
  EXPECT_NE(with([](auto& k) { k["sites"][0]["x_um"] = "left"; }).find("sites[0].x_um"), std::string::npos);
  EXPECT_NE(with([](auto& k) { k["sites"][0]["depth"] = 1; }).find("unknown key 'depth'"), std::string::npos);
  EXPECT_NE(with([](auto& k) { k.erase("cameras"); }).find("cameras: missing"), std::string::npos);
  EXPECT_NE(with([](auto& k) { k["cameras"][0]["size_px"] = {640}; }).find("size_px"), std::string::npos);
  EXPECT_NE(error_of("{not json").find("not valid JSON"), std::string::npos);
  EXPECT_NE(with([](auto& k) { k["cameras"][0]["pipeline"] = "levels:blak=3"; }).find("cameras[0].pipeline"),
            std::string::npos);
}

TEST(RigConfig, CamerasMayBeGenICamCamerasWithTheirOptionsChecked) {
  nlohmann::json j = nlohmann::json::parse(rig_to_json_text(rig_preset("paper")));
  j["cameras"][2]["source"] = "aravis:Aravis-Fake-GV01?width=640&height=480&pixel_format=Mono8";
  EXPECT_EQ(rig_from_json_text(j.dump(), "rig.json").cameras[2].source, j["cameras"][2]["source"]);
  j["cameras"][2]["source"] = "aravis:Aravis-Fake-GV01?colour=red";
  const std::string m = error_of(j.dump());
  EXPECT_NE(m.find("cameras[2].source: aravis:Aravis-Fake-GV01?colour=red: unknown option 'colour'"), std::string::npos)
      << m;
}

TEST(RigConfig, UnknownPresetOrMissingFileIsAnError) {
  EXPECT_THROW(rig_preset("fancy"), InputError);
  EXPECT_THROW(load_rig("/no/such/rig.json"), InputError);
}

TEST(RigConfig, NetworkSecurityRoundTripsAndIsValidated) {
  const std::string key_a = "rq:rM>}U?@Lns47E1%kR.o@n%FcmmsL/@{H8]yf7",
                    key_b = "Yne@$w-vo<fVvi]a<NY6T1ed:M$fCG*[IaLV{hID";
  RigConfig rig = rig_preset("paper");
  EXPECT_DOUBLE_EQ(rig.network.stage_watchdog_ms, 200);
  EXPECT_FALSE(rig.network.security.configured());
  rig.network.stage_telemetry = "tcp://127.0.0.1:*";
  rig.network.stage_watchdog_ms = 350;
  rig.network.security.server_secret_key_file = "/keys/stage.key";
  rig.network.security.server_public_key = key_a;
  rig.network.security.client_secret_key_file = "/keys/client.key";
  rig.network.security.authorized_client_keys = {key_b};
  rig.network.security.authenticate_telemetry = true;
  const RigConfig back = rig_from_json_text(rig_to_json_text(rig), "x");
  EXPECT_EQ(back.network.stage_telemetry, "tcp://127.0.0.1:*");
  EXPECT_DOUBLE_EQ(back.network.stage_watchdog_ms, 350);
  EXPECT_EQ(back.network.security.server_secret_key_file, "/keys/stage.key");
  EXPECT_EQ(back.network.security.server_public_key, key_a);
  EXPECT_EQ(back.network.security.authorized_client_keys, std::vector<std::string>{key_b});
  EXPECT_TRUE(back.network.security.authenticate_telemetry);

  nlohmann::json j = nlohmann::json::parse(rig_to_json_text(rig));
  auto with = [&](auto edit) {
    nlohmann::json k = j;
    edit(k);
    return error_of(k.dump());
  };
  EXPECT_EQ(with([](auto&) {}), "");
  EXPECT_NE(with([](auto& k) {
              k["network"]["security"]["authorized_client_keys"] = {"short"};
            }).find("network.security.authorized_client_keys[0]"),
            std::string::npos);
  EXPECT_NE(with([](auto& k) {
              k["network"]["security"]["authorized_client_keys"] = nlohmann::json::array();
            }).find("at least one authorised client"),
            std::string::npos);
  EXPECT_NE(with([](auto& k) { k["network"]["security"]["server_public_key"] = "x"; }).find("server_public_key"),
            std::string::npos);
  EXPECT_NE(with([](auto& k) { k["network"]["security"]["secret"] = "x"; }).find("unknown key 'secret'"),
            std::string::npos);
  EXPECT_NE(with([](auto& k) { k["network"]["stage"] = "localhost:5561"; }).find("network.stage"), std::string::npos);
  EXPECT_NE(with([](auto& k) { k["network"]["stage_watchdog_ms"] = 0; }).find("stage_watchdog_ms"), std::string::npos);
}

}  // namespace
}  // namespace multiscope::rig
