// multiscope histogram: the 256-bin histogram of an image and its statistics,
// optionally plotted (gnuplot).
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.h"
#include "filter_json.h"
#include "gnuplot.h"
#include "multiscope/common/error.h"
#include "multiscope/filter/histogram.h"
#include "multiscope/image/grey.h"
#include "quiet_stderr.h"

namespace multiscope::cli {

namespace {
struct HistogramArgs {
  std::string image, plot;
  bool json = false;
};

void plot_histogram(const filter::Histogram& h, const std::string& title, const std::string& out) {
  std::ostringstream s;
  s << gnuplot_png_terminal(800, 360) << "set output " << gnuplot_quote(out) << "\n"
    << "set title " << gnuplot_quote(title) << " noenhanced\n"
    << "set tmargin 4\nset xrange [-0.5:255.5]\nset xtics 0,32,255\nset yrange [0:*]\n"
    << "set xlabel 'grey level'\nset ylabel 'pixels'\nunset key\n"
    << "set style fill solid 1.0 noborder\nset boxwidth 1\n";
  const filter::HistogramStats& st = h.stats;
  for (const auto& [level, name] : {std::pair{st.p1, "p1"}, std::pair{st.p50, "p50"}, std::pair{st.p99, "p99"}})
    s << "set arrow from " << level << ", graph 0 to " << level << ", graph 1 nohead dt 2 lc rgb '#c03030'\n"
      << "set label " << gnuplot_quote(name) << " at " << level << ", graph 1.03 center tc rgb '#c03030'\n";
  s << "$bins << EOD\n";
  for (int g = 0; g < 256; ++g) s << g << " " << h.bins[g] << "\n";
  s << "EOD\nplot $bins using 1:2 with boxes lc rgb '#404040'\n";
  run_gnuplot(s.str(), "--plot " + out);
}

void run_histogram(const HistogramArgs& a) {
  const cv::Mat img = quietly([&] { return image::read_grey8(a.image); });
  const filter::Histogram h = filter::compute_histogram(img);
  if (!a.plot.empty()) {
    const std::filesystem::path dir = std::filesystem::path(a.plot).parent_path();
    std::error_code ec;
    if (!dir.empty() && !std::filesystem::is_directory(dir, ec))
      throw InputError("--plot " + a.plot + ": no such directory");
    const filter::HistogramStats& s = h.stats;
    char title[160];
    std::snprintf(title, sizeof title, "mean %.1f, std %.1f, p1 %d, p50 %d, p99 %d", s.mean, s.std, s.p1, s.p50, s.p99);
    plot_histogram(h, std::filesystem::path(a.image).filename().string() + ": " + title, a.plot);
  }
  if (a.json) {
    nlohmann::json j{{"image", a.image}, {"bins", h.bins}, {"stats", stats_json(h.stats)}};
    if (!a.plot.empty()) j["plot"] = a.plot;
    std::cout << j.dump() << "\n";
    return;
  }
  const filter::HistogramStats& s = h.stats;
  std::printf("%s: %llu pixels, mean %.2f, std %.2f, min %d, p1 %d, p50 %d, p99 %d, max %d\n", a.image.c_str(),
              static_cast<unsigned long long>(s.pixels), s.mean, s.std, s.min, s.p1, s.p50, s.p99, s.max);
  if (!a.plot.empty()) std::printf("plot written to %s\n", a.plot.c_str());
}
}  // namespace

void add_histogram_command(CLI::App& app) {
  auto a = std::make_shared<HistogramArgs>();
  CLI::App* c = app.add_subcommand("histogram", "Grey-level histogram of an image and its statistics");
  c->add_option("IMAGE", a->image, "Image")->required();
  c->add_option("--plot", a->plot, "Write the histogram as a PNG plot (gnuplot) to this path");
  c->add_flag("--json", a->json, "Print one JSON object: bins and stats");
  c->callback([a] { run_histogram(*a); });
}

}  // namespace multiscope::cli
