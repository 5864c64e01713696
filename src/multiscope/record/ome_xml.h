#pragma once
// The OME-XML of one camera's recording (OME schema 2016-06): one Image of
// 8-bit grey planes over time, its pixel size in micrometres, and per plane
// the time, the stage position and the exposure. Written by OmeTiffWriter
// into the first page's ImageDescription; read back for replay. Numbers are
// written in their shortest form that reads back to the same double, so a
// replay sees the recorded values bit for bit.
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

namespace multiscope::record {

struct OmePlane {
  double delta_t_s = 0;                    // DeltaT: the frame's time on its camera's clock
  std::optional<cv::Point3d> position_um;  // PositionX/Y/Z: the stage when the frame was taken
  std::optional<double> exposure_s;        // ExposureTime, when the camera says
};

struct OmeImage {
  std::string name;  // the camera's name
  cv::Size size_px;
  std::optional<double> physical_size_x_um, physical_size_y_um;  // one pixel's width and height
  std::vector<OmePlane> planes;
};

// One <Plane .../> element for time index `t`.
std::string ome_plane_xml(const OmePlane& plane, uint64_t t);
// The whole document: `image`'s header (its planes are ignored) around
// `plane_count` Plane elements already made by ome_plane_xml.
std::string ome_xml(const OmeImage& image, uint64_t plane_count, const std::string& planes_xml);
// The document's first Image. InputError naming `what` when the text is not
// OME-XML, a number does not parse or a unit is not one we convert.
OmeImage parse_ome_xml(const std::string& xml, const std::string& what);

// XML text escaped for an attribute value.
std::string xml_escape(const std::string& text);
// The shortest decimal text that reads back as exactly `v`.
std::string exact_number(double v);

}  // namespace multiscope::record
