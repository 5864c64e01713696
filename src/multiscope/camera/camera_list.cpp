#include "multiscope/camera/camera_list.h"

#include <arv.h>
#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>

namespace multiscope::camera {

namespace {

std::string text(const char* s) { return s ? s : ""; }

std::vector<CameraDevice> aravis_cameras() {
  arv_update_device_list();
  std::vector<CameraDevice> out;
  for (unsigned i = 0; i < arv_get_n_devices(); ++i) {
    CameraDevice d;
    d.kind = "aravis";
    d.id = text(arv_get_device_id(i));
    d.source = "aravis:" + d.id;
    d.vendor = text(arv_get_device_vendor(i));
    d.model = text(arv_get_device_model(i));
    d.serial = text(arv_get_device_serial_nbr(i));
    d.address = text(arv_get_device_address(i));
    d.protocol = text(arv_get_device_protocol(i));
    out.push_back(std::move(d));
  }
  return out;
}

// /dev/videoN nodes that capture video (a camera has one or more of them;
// metadata nodes are left out).
std::vector<CameraDevice> v4l2_cameras() {
  std::vector<std::pair<int, std::string>> nodes;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/dev", ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("video", 0) != 0 || name.size() == 5) continue;
    const std::string n = name.substr(5);
    if (!std::all_of(n.begin(), n.end(), [](char c) { return c >= '0' && c <= '9'; })) continue;
    nodes.emplace_back(std::stoi(n), e.path().string());
  }
  std::sort(nodes.begin(), nodes.end());
  std::vector<CameraDevice> out;
  for (const auto& [index, path] : nodes) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK);
    if (fd < 0) continue;
    v4l2_capability cap{};
    const bool ok = ::ioctl(fd, VIDIOC_QUERYCAP, &cap) == 0;
    ::close(fd);
    const unsigned caps = cap.capabilities & V4L2_CAP_DEVICE_CAPS ? cap.device_caps : cap.capabilities;
    if (!ok || !(caps & V4L2_CAP_VIDEO_CAPTURE)) continue;
    CameraDevice d;
    d.kind = "v4l2";
    d.id = path;
    d.source = "device:" + std::to_string(index);
    d.vendor = text(reinterpret_cast<const char*>(cap.driver));
    d.model = text(reinterpret_cast<const char*>(cap.card));
    d.address = text(reinterpret_cast<const char*>(cap.bus_info));
    d.protocol = "V4L2";
    out.push_back(std::move(d));
  }
  return out;
}

}  // namespace

std::vector<CameraDevice> list_cameras() {
  std::vector<CameraDevice> out = aravis_cameras();
  for (CameraDevice& d : v4l2_cameras()) out.push_back(std::move(d));
  return out;
}

}  // namespace multiscope::camera
