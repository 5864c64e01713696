#include "multiscope/sim/microscope.h"

#include <cmath>

#include "multiscope/common/error.h"
#include "multiscope/sim/compositor.h"
#include "multiscope/sim/defocus.h"
#include "multiscope/sim/plate.h"
#include "multiscope/sim/random.h"
#include "multiscope/sim/sensor.h"
#include "multiscope/sim/shapes.h"

namespace multiscope::sim {

struct MicroscopeSimulator::Impl {
  OpticsPreset optics;
  Scene scene;
  std::vector<geometry::ViewGeometry> views;
  // Built once, shared by the simulators with_objects() derives.
  std::shared_ptr<const PlateRenderer> plate;
  std::shared_ptr<const std::vector<SensorModel>> sensors;
  std::vector<ObjectShape> parts;
  std::optional<ObjectShape> gripper;
  std::vector<ObjectShape> sites;

  void set_objects() {
    sites.clear();
    for (const Site& t : scene.sites) sites.push_back(site_shape(t));
    parts.clear();
    for (const PlacedPart& p : scene.parts) parts.push_back(part_shape(p.spec));
    gripper.reset();
    if (scene.gripper) gripper = gripper_shape(*scene.gripper);
  }
  void check_camera(int camera) const {
    if (camera < 0 || camera >= int(views.size()))
      throw InputError("simulator: camera " + std::to_string(camera) + " out of range (0.." +
                       std::to_string(int(views.size()) - 1) + ")");
  }
};

MicroscopeSimulator::MicroscopeSimulator(OpticsPreset optics, Scene scene) {
  validate(optics);
  validate(scene);
  auto impl = std::make_shared<Impl>();
  impl->optics = std::move(optics);
  impl->scene = std::move(scene);
  for (const CameraOptics& c : impl->optics.cameras) impl->views.push_back(c.truth);
  impl->plate = std::make_shared<const PlateRenderer>(impl->scene.plate, impl->scene.seed, impl->views);
  auto sensors = std::make_shared<std::vector<SensorModel>>();
  for (const CameraOptics& c : impl->optics.cameras) sensors->emplace_back(c);
  impl->sensors = std::move(sensors);
  impl->set_objects();
  impl_ = std::move(impl);
}

MicroscopeSimulator MicroscopeSimulator::with_objects(std::vector<PlacedPart> parts,
                                                      std::optional<Gripper> gripper) const {
  auto impl = std::make_shared<Impl>(*impl_);
  impl->scene.parts = std::move(parts);
  impl->scene.gripper = std::move(gripper);
  validate(impl->scene);
  impl->set_objects();
  return MicroscopeSimulator(std::shared_ptr<const Impl>(std::move(impl)));
}

cv::Mat MicroscopeSimulator::render_ideal(int camera, cv::Point3d stage_um, bool defocus) const {
  const Impl& s = *impl_;
  s.check_camera(camera);
  if (!std::isfinite(stage_um.x) || !std::isfinite(stage_um.y) || !std::isfinite(stage_um.z))
    throw InputError("simulator: stage position is not finite");
  const CameraOptics& cam = s.optics.cameras[size_t(camera)];
  // World heights: the plate at -z, what lies on it above that, the gripper where it hangs.
  const double plate_z_um = -stage_um.z;
  cv::Mat image;
  s.plate->render(camera, {stage_um.x, stage_um.y}, image);
  if (defocus) defocus_blur(image, cam.defocus_sigma_px(plate_z_um), cv::BORDER_REFLECT);
  CoverageRaster raster;
  std::vector<double> blur;
  auto surface_blur = [&](const ObjectShape& shape, double base_z_um) -> const std::vector<double>& {
    blur.clear();
    for (const Surface& f : shape.surfaces) blur.push_back(defocus ? cam.defocus_sigma_px(base_z_um + f.z_um) : 0.0);
    return blur;
  };
  const cv::Matx23d& px_from_um = cam.truth.px_from_um;
  for (size_t i = 0; i < s.sites.size(); ++i) {  // printed on the plate: its height, its blur
    const Site& t = s.scene.sites[i];
    const cv::Matx23d m =
        compose(px_from_um, world_from_local({t.x_um + stage_um.x, t.y_um + stage_um.y}, t.angle_deg));
    draw_object(s.sites[i], m, surface_blur(s.sites[i], plate_z_um), image, raster);
  }
  for (size_t i = 0; i < s.parts.size(); ++i) {
    const PlacedPart& p = s.scene.parts[i];
    const cv::Matx23d m =
        compose(px_from_um, world_from_local({p.x_um + stage_um.x, p.y_um + stage_um.y}, p.angle_deg));
    draw_object(s.parts[i], m, surface_blur(s.parts[i], plate_z_um + p.z_um), image, raster);
  }
  if (s.gripper) {  // on the manipulator, above the parts: drawn last, not moved by the stage
    const Gripper& g = *s.scene.gripper;
    const cv::Matx23d m = compose(px_from_um, world_from_local({g.x_um, g.y_um}, g.angle_deg));
    draw_object(*s.gripper, m, surface_blur(*s.gripper, g.z_um), image, raster);
  }
  return image;
}

cv::Mat MicroscopeSimulator::render_view(int camera, cv::Point3d stage_um, uint64_t frame_index,
                                         const RenderOptions& opt) const {
  const cv::Mat radiance = render_ideal(camera, stage_um, opt.defocus);
  cv::Mat frame;
  const uint64_t seed = stream_seed(impl_->scene.seed, frame_index, uint64_t(camera), 0x6E6F697365ull);  // "noise"
  (*impl_->sensors)[size_t(camera)].expose(radiance, seed, opt.photometry, opt.sensor, frame);
  return frame;
}

std::vector<cv::Mat> MicroscopeSimulator::render(cv::Point3d stage_um, uint64_t frame_index,
                                                 const RenderOptions& opt) const {
  std::vector<cv::Mat> frames;
  for (int c = 0; c < camera_count(); ++c) frames.push_back(render_view(c, stage_um, frame_index, opt));
  return frames;
}

FrameTruth MicroscopeSimulator::truth(cv::Point3d stage_um, uint64_t frame_index) const {
  return frame_truth(impl_->optics, impl_->scene, stage_um, frame_index);
}

const OpticsPreset& MicroscopeSimulator::optics() const { return impl_->optics; }
const Scene& MicroscopeSimulator::scene() const { return impl_->scene; }
int MicroscopeSimulator::camera_count() const { return int(impl_->views.size()); }
std::vector<geometry::ViewGeometry> MicroscopeSimulator::true_views() const { return impl_->views; }

}  // namespace multiscope::sim
