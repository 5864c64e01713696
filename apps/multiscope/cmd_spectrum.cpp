// multiscope spectrum: the log-magnitude spectrum of an image, and the
// periodic peaks notch:auto would remove.
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "commands.h"
#include "filter_json.h"
#include "multiscope/common/error.h"
#include "multiscope/filter/notch.h"
#include "multiscope/filter/steps.h"
#include "multiscope/image/grey.h"
#include "quiet_stderr.h"

namespace multiscope::cli {

namespace {
struct SpectrumArgs {
  std::string image, out, notch = "auto";
  bool json = false, mark = false;
};

void run_spectrum(const SpectrumArgs& a) {
  filter::NotchOptions o = filter::parse_notch_args(a.notch, "--notch");
  if (o.mode == filter::NotchMode::mask) throw InputError("--notch: mask: the spectrum lists found or given peaks");
  const cv::Mat img = quietly([&] { return image::read_grey8(a.image); });
  filter::NotchFilter f(o, filter::FftBackend::fftw, filter::FftPlanning::estimate);
  const std::vector<filter::SpectralPeak> peaks = f.find(img);
  cv::Mat display = filter::spectrum_display(img);
  if (a.mark) filter::mark_peaks(display, peaks, 2 * o.width_bins + 2);
  bool written = false;
  try {
    written = quietly([&] { return cv::imwrite(a.out, display); });
  } catch (const cv::Exception& e) {
    throw InputError(a.out + ": cannot write image (" + e.err + ")");
  }
  if (!written) throw InputError(a.out + ": cannot write image (unknown extension or unwritable path)");
  if (a.json) {
    std::cout << nlohmann::json{{"image", a.image},
                                {"width", img.cols},
                                {"height", img.rows},
                                {"out", a.out},
                                {"peaks", peaks_json(peaks)}}
                     .dump()
              << "\n";
    return;
  }
  std::printf("%s (%dx%d): spectrum written to %s; %zu periodic peaks\n", a.image.c_str(), img.cols, img.rows,
              a.out.c_str(), peaks.size());
  for (const auto& p : peaks)
    std::printf("  u %8.2f  v %8.2f  period %7.2f px  angle %6.1f deg  %5.1f dB\n", p.u_bins, p.v_bins, p.period_px,
                p.angle_deg, p.strength_db);
}
}  // namespace

void add_spectrum_command(CLI::App& app) {
  auto a = std::make_shared<SpectrumArgs>();
  CLI::App* c = app.add_subcommand("spectrum", "Log-magnitude spectrum and the periodic peaks notch:auto removes");
  c->add_option("IMAGE", a->image, "Image")->required();
  c->add_option("--out", a->out, "Where to write the spectrum (8-bit, centred: DC in the middle)")->required();
  c->add_option("--notch", a->notch, "notch arguments for the peak search (default 'auto'; e.g. 'threshold=8')");
  c->add_flag("--mark", a->mark, "Ring the peaks on the written spectrum");
  c->add_flag("--json", a->json, "Print one JSON object: the peaks in bins (u, v), period, angle, strength");
  c->callback([a] { run_spectrum(*a); });
}

}  // namespace multiscope::cli
