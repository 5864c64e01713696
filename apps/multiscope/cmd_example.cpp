// multiscope example: writes a scene and a model with a known pose, so that
// `make run` has something to match before the simulator exists.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "commands.h"
#include "multiscope/common/error.h"
#include "multiscope/image/synthetic.h"
#include "output_dir.h"

namespace multiscope::cli {

namespace {
struct ExampleArgs {
  std::string out = "out/example";
  uint64_t seed = 1;
  double x = 412.25, y = 201.75, angle = 25.0;
  bool json = false;
};

void run_example(const ExampleArgs& a) {
  make_output_dir(a.out);
  const cv::Mat texture = image::random_texture({800, 800}, a.seed, 2.0);
  // The model is the 128x128 patch around (400, 400); its centre is (63.5, 63.5).
  const cv::Mat model = texture(cv::Rect(336, 336, 128, 128)).clone();
  const cv::Mat scene = image::place(texture, {640, 480}, 399.5, 399.5, a.x, a.y, a.angle);
  const std::string mp = a.out + "/model.png", sp = a.out + "/scene.png";
  if (!cv::imwrite(mp, model) || !cv::imwrite(sp, scene)) throw RuntimeFailure(a.out + ": cannot write images");
  if (a.json) {
    std::cout << nlohmann::json{{"model", mp}, {"image", sp}, {"x", a.x}, {"y", a.y}, {"angle", a.angle}}.dump()
              << "\n";
  } else {
    std::printf("wrote %s and %s; truth: x %.3f y %.3f angle %.3f deg\n", mp.c_str(), sp.c_str(), a.x, a.y, a.angle);
  }
}
}  // namespace

void add_example_command(CLI::App& app) {
  auto a = std::make_shared<ExampleArgs>();
  CLI::App* c = app.add_subcommand("example", "Write an example scene and model with a known pose");
  c->add_option("--out", a->out, "Output directory (default out/example)");
  c->add_option("--seed", a->seed, "Texture seed");
  c->add_option("--x", a->x, "Model centre x in the scene, px");
  c->add_option("--y", a->y, "Model centre y in the scene, px");
  c->add_option("--angle", a->angle, "Model angle in the scene, degrees counter-clockwise");
  c->add_flag("--json", a->json, "Print one JSON object");
  c->callback([a] { run_example(*a); });
}

}  // namespace multiscope::cli
