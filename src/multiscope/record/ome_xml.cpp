#include "multiscope/record/ome_xml.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <map>

#include "multiscope/common/error.h"

namespace multiscope::record {

namespace {

const char* kMicron = "\xC2\xB5m";  // "µm", the OME unit, in UTF-8

std::string attr(const char* name, double v) { return std::string(" ") + name + "=\"" + exact_number(v) + "\""; }
std::string attr(const char* name, const std::string& v) { return std::string(" ") + name + "=\"" + v + "\""; }

// The elements of one name with their attributes, in document order, up to `stop`.
using Attributes = std::map<std::string, std::string>;

std::string unescape(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] != '&') {
      out.push_back(s[i]);
      continue;
    }
    const size_t end = s.find(';', i);
    const std::string ent = end == std::string::npos ? "" : s.substr(i + 1, end - i - 1);
    static const std::map<std::string, char> named = {
        {"amp", '&'}, {"lt", '<'}, {"gt", '>'}, {"quot", '"'}, {"apos", '\''}};
    const auto it = named.find(ent);
    if (it == named.end()) {
      out.push_back('&');
      continue;
    }
    out.push_back(it->second);
    i = end;
  }
  return out;
}

// The attributes of the element whose name ends at `pos` (just after "<Name").
Attributes parse_attributes(const std::string& xml, size_t pos, const std::string& what) {
  Attributes a;
  while (pos < xml.size()) {
    while (pos < xml.size() && std::isspace(static_cast<unsigned char>(xml[pos]))) ++pos;
    if (pos >= xml.size() || xml[pos] == '/' || xml[pos] == '>') return a;
    const size_t eq = xml.find('=', pos);
    if (eq == std::string::npos) break;
    std::string name = xml.substr(pos, eq - pos);
    while (!name.empty() && std::isspace(static_cast<unsigned char>(name.back()))) name.pop_back();
    size_t q = eq + 1;
    while (q < xml.size() && std::isspace(static_cast<unsigned char>(xml[q]))) ++q;
    if (q >= xml.size() || (xml[q] != '"' && xml[q] != '\'')) break;
    const size_t close = xml.find(xml[q], q + 1);
    if (close == std::string::npos) break;
    a[name] = unescape(xml.substr(q + 1, close - q - 1));
    pos = close + 1;
  }
  throw InputError(what + ": OME-XML: an element's attributes are malformed");
}

// Positions just after "<Name" of each element `name` within [from, to).
std::vector<size_t> elements(const std::string& xml, const std::string& name, size_t from, size_t to) {
  std::vector<size_t> out;
  const std::string open = "<" + name;
  for (size_t p = xml.find(open, from); p != std::string::npos && p < to; p = xml.find(open, p + 1)) {
    const size_t end = p + open.size();
    if (end < xml.size() && (std::isspace(static_cast<unsigned char>(xml[end])) || xml[end] == '/' || xml[end] == '>'))
      out.push_back(end);
  }
  return out;
}

double number(const Attributes& a, const std::string& key, const std::string& what) {
  const std::string& s = a.at(key);
  double v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size() || !std::isfinite(v))
    throw InputError(what + ": OME-XML: " + key + "=\"" + s + "\" is not a number");
  return v;
}

std::optional<double> scaled(const Attributes& a, const std::string& key, const std::string& what,
                             const std::map<std::string, double>& units, const std::string& default_unit) {
  if (!a.count(key)) return std::nullopt;
  const auto u = a.find(key + "Unit");
  const std::string unit = u == a.end() ? default_unit : u->second;
  const auto f = units.find(unit);
  if (f == units.end()) throw InputError(what + ": OME-XML: " + key + "Unit \"" + unit + "\" is not supported");
  return number(a, key, what) * f->second;
}

const std::map<std::string, double>& length_units() {
  static const std::map<std::string, double> u = {{kMicron, 1.0}, {"\xCE\xBCm", 1.0}, {"um", 1.0},
                                                  {"nm", 1e-3},   {"mm", 1e3},        {"m", 1e6}};
  return u;
}
const std::map<std::string, double>& time_units() {
  static const std::map<std::string, double> u = {{"s", 1.0},          {"ms", 1e-3}, {"\xC2\xB5s", 1e-6},
                                                  {"\xCE\xBCs", 1e-6}, {"us", 1e-6}, {"ns", 1e-9}};
  return u;
}

}  // namespace

std::string exact_number(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string xml_escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out.push_back(c);
    }
  }
  return out;
}

std::string ome_plane_xml(const OmePlane& p, uint64_t t) {
  std::string s = "<Plane TheZ=\"0\" TheC=\"0\" TheT=\"" + std::to_string(t) + "\"";
  s += attr("DeltaT", p.delta_t_s) + attr("DeltaTUnit", std::string("s"));
  if (p.exposure_s) s += attr("ExposureTime", *p.exposure_s) + attr("ExposureTimeUnit", std::string("s"));
  if (p.position_um) {
    s += attr("PositionX", p.position_um->x) + attr("PositionXUnit", std::string(kMicron));
    s += attr("PositionY", p.position_um->y) + attr("PositionYUnit", std::string(kMicron));
    s += attr("PositionZ", p.position_um->z) + attr("PositionZUnit", std::string(kMicron));
  }
  return s + "/>";
}

std::string ome_xml(const OmeImage& im, uint64_t n, const std::string& planes_xml) {
  std::string s =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<OME xmlns=\"http://www.openmicroscopy.org/Schemas/OME/2016-06\" "
      "xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
      "xsi:schemaLocation=\"http://www.openmicroscopy.org/Schemas/OME/2016-06 "
      "http://www.openmicroscopy.org/Schemas/OME/2016-06/ome.xsd\" Creator=\"multiscope\">"
      "<Image ID=\"Image:0\"" +
      attr("Name", xml_escape(im.name)) + "><Pixels ID=\"Pixels:0\" DimensionOrder=\"XYZCT\" Type=\"uint8\"" +
      attr("SizeX", std::to_string(im.size_px.width)) + attr("SizeY", std::to_string(im.size_px.height)) +
      " SizeZ=\"1\" SizeC=\"1\"" + attr("SizeT", std::to_string(n));
  if (im.physical_size_x_um)
    s += attr("PhysicalSizeX", *im.physical_size_x_um) + attr("PhysicalSizeXUnit", std::string(kMicron));
  if (im.physical_size_y_um)
    s += attr("PhysicalSizeY", *im.physical_size_y_um) + attr("PhysicalSizeYUnit", std::string(kMicron));
  s += " BigEndian=\"false\" SignificantBits=\"8\" Interleaved=\"false\">";
  s += "<Channel ID=\"Channel:0:0\" SamplesPerPixel=\"1\"><LightPath/></Channel>";
  s += "<TiffData IFD=\"0\" PlaneCount=\"" + std::to_string(n) + "\"/>";
  return s + planes_xml + "</Pixels></Image></OME>\n";
}

OmeImage parse_ome_xml(const std::string& xml, const std::string& what) {
  if (xml.find("<OME") == std::string::npos) throw InputError(what + ": no OME-XML in the first page's description");
  const auto images = elements(xml, "Image", 0, xml.size());
  if (images.empty()) throw InputError(what + ": OME-XML without an Image");
  const size_t end_image = std::min(xml.find("</Image>", images[0]), xml.size());
  OmeImage im;
  const Attributes ia = parse_attributes(xml, images[0], what);
  if (ia.count("Name")) im.name = ia.at("Name");
  const auto pixels = elements(xml, "Pixels", images[0], end_image);
  if (pixels.empty()) throw InputError(what + ": OME-XML Image without Pixels");
  const Attributes pa = parse_attributes(xml, pixels[0], what);
  for (const char* k : {"SizeX", "SizeY", "SizeT"})
    if (!pa.count(k)) throw InputError(what + ": OME-XML Pixels without " + k);
  im.size_px = {int(number(pa, "SizeX", what)), int(number(pa, "SizeY", what))};
  im.physical_size_x_um = scaled(pa, "PhysicalSizeX", what, length_units(), kMicron);
  im.physical_size_y_um = scaled(pa, "PhysicalSizeY", what, length_units(), kMicron);
  const double size_t_planes = number(pa, "SizeT", what);
  if (size_t_planes < 0 || size_t_planes > 1e9) throw InputError(what + ": OME-XML SizeT out of range");
  im.planes.resize(size_t(size_t_planes));
  for (const size_t at : elements(xml, "Plane", pixels[0], end_image)) {
    const Attributes a = parse_attributes(xml, at, what);
    const double t = a.count("TheT") ? number(a, "TheT", what) : 0;
    if (t < 0 || t >= double(im.planes.size())) throw InputError(what + ": OME-XML Plane TheT outside SizeT");
    OmePlane& p = im.planes[size_t(t)];
    p.delta_t_s = scaled(a, "DeltaT", what, time_units(), "s").value_or(0);
    p.exposure_s = scaled(a, "ExposureTime", what, time_units(), "s");
    const auto x = scaled(a, "PositionX", what, length_units(), kMicron);
    const auto y = scaled(a, "PositionY", what, length_units(), kMicron);
    const auto z = scaled(a, "PositionZ", what, length_units(), kMicron);
    if (x && y) p.position_um = cv::Point3d(*x, *y, z.value_or(0));
  }
  return im;
}

}  // namespace multiscope::record
