#include "multiscope/db/parts_db.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "multiscope/common/error.h"
#include "multiscope/db/schema.h"

namespace multiscope::db {

namespace {

std::string quoted(const std::string& name) { return "part '" + name + "'"; }

void validate(const std::string& name, const PartShape& s, double body_width_um) {
  if (!(std::isfinite(s.height_um) && s.height_um > 0)) throw InputError(quoted(name) + ": height must be positive");
  if (!(std::isfinite(s.lead_height_um) && s.lead_height_um >= 0 && s.lead_height_um <= s.height_um))
    throw InputError(quoted(name) + ": lead height must be between 0 and the part's height");
  if (!(std::isfinite(s.lead_span_um) && s.lead_span_um >= body_width_um))
    throw InputError(quoted(name) + ": lead span must be at least the body's width (" + std::to_string(body_width_um) +
                     " um)");
}

void validate(const NewPart& p) {
  if (p.name.empty()) throw InputError("part name: must not be empty");
  if (p.name.size() > 200) throw InputError(quoted(p.name.substr(0, 40) + "...") + ": name longer than 200 characters");
  for (const unsigned char ch : p.name)
    if (ch < 0x20 || ch == 0x7f) throw InputError("part name: control characters are not allowed");
  if (std::isspace((unsigned char)p.name.front()) || std::isspace((unsigned char)p.name.back()))
    throw InputError(quoted(p.name) + ": name must not start or end with a space");
  if (!(std::isfinite(p.size_um.width) && std::isfinite(p.size_um.height) && p.size_um.width > 0 &&
        p.size_um.height > 0))
    throw InputError(quoted(p.name) + ": size must be two positive lengths in um");
  if (p.grasp_um && !(std::isfinite(p.grasp_um->x) && std::isfinite(p.grasp_um->y)))
    throw InputError(quoted(p.name) + ": grasp point must be finite");
  if (p.shape) validate(p.name, *p.shape, p.size_um.height);
}

void validate(const std::string& name, const TaughtModels& m) {
  if (m.views.empty()) throw InputError(quoted(name) + ": no models to store");
  if (!std::isfinite(m.angle_deg)) throw InputError(quoted(name) + ": model angle must be finite");
  for (size_t i = 0; i < m.views.size(); ++i) {
    const ViewModel& v = m.views[i];
    if (!(v.zoom > 0) || !std::isfinite(v.zoom)) throw InputError(quoted(name) + ": model zoom must be positive");
    if (v.model_file.empty()) throw InputError(quoted(name) + ": empty model for view " + v.view_name);
    for (size_t j = 0; j < i; ++j)
      if (m.views[j].zoom == v.zoom) throw InputError(quoted(name) + ": two models for zoom " + std::to_string(v.zoom));
  }
}

}  // namespace

PartsDb PartsDb::open(const std::string& path, Access access) {
  if (path.empty()) throw InputError("parts database: empty file name");
  std::error_code ec;
  if (access != Access::read_write && !std::filesystem::exists(path, ec))
    throw InputError(path + ": no such parts database");
  if (std::filesystem::is_directory(path, ec)) throw InputError(path + ": is a directory, not a parts database");
  sqlite::Connection c(path, access == Access::read_only ? sqlite::Connection::Mode::read_only
                                                         : sqlite::Connection::Mode::read_write_create);
  const int version = prepare_schema(c);
  return PartsDb(std::move(c), version);
}

int64_t PartsDb::insert_part(const NewPart& p) {
  sqlite::Statement s(c_,
                      "INSERT INTO parts (name, description, length_um, width_um, created_utc, grasp_x_um, "
                      "grasp_y_um, notes, height_um, lead_height_um, lead_span_um) "
                      "VALUES (?1, ?2, ?3, ?4, strftime('%Y-%m-%dT%H:%M:%SZ', 'now'), ?5, ?6, ?7, ?8, ?9, ?10)");
  s.bind_text(1, p.name).bind_text(2, p.description).bind(3, p.size_um.width).bind(4, p.size_um.height);
  if (p.grasp_um)
    s.bind(5, p.grasp_um->x).bind(6, p.grasp_um->y);
  else
    s.bind_null(5).bind_null(6);
  s.bind_text(7, p.notes);
  if (p.shape)
    s.bind(8, p.shape->height_um).bind(9, p.shape->lead_height_um).bind(10, p.shape->lead_span_um);
  else
    s.bind_null(8).bind_null(9).bind_null(10);
  s.run();
  return c_.last_insert_rowid();
}

void PartsDb::insert_models(int64_t part_id, const TaughtModels& m) {
  sqlite::Statement del(c_, "DELETE FROM part_models WHERE part_id = ?1");
  del.bind(1, part_id).run();
  sqlite::Statement a(c_, "UPDATE parts SET model_angle_deg = ?2 WHERE id = ?1");
  a.bind(1, part_id).bind(2, m.angle_deg).run();
  sqlite::Statement s(c_,
                      "INSERT INTO part_models (part_id, zoom, view_index, view_name, model, source_png, mask_png, "
                      "model_width_px, model_height_px, region_cx_px, region_cy_px, region_w_px, region_h_px, "
                      "region_angle_deg, offset_x_px, offset_y_px) "
                      "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16)");
  for (const ViewModel& v : m.views) {
    s.reset();
    s.bind(1, part_id).bind(2, v.zoom).bind(3, int64_t(v.view_index)).bind_text(4, v.view_name);
    s.bind_text(5, v.model_file).bind_blob(6, v.source_png).bind_blob(7, v.mask_png);
    s.bind(8, int64_t(v.model_size_px.width)).bind(9, int64_t(v.model_size_px.height));
    s.bind(10, double(v.region_px.center.x)).bind(11, double(v.region_px.center.y));
    s.bind(12, double(v.region_px.size.width)).bind(13, double(v.region_px.size.height));
    // Stored counter-clockwise, as every angle of the project's files.
    s.bind(14, -double(v.region_px.angle));
    s.bind(15, v.center_offset_px.x).bind(16, v.center_offset_px.y);
    s.run();
  }
}

void PartsDb::add(const NewPart& p) {
  validate(p);
  sqlite::Transaction tx(c_);
  if (contains(p.name)) throw InputError(quoted(p.name) + ": already in " + path());
  insert_part(p);
  tx.commit();
}

bool PartsDb::add_if_missing(const NewPart& p, const TaughtModels& m) {
  validate(p);
  validate(p.name, m);
  sqlite::Transaction tx(c_);
  if (contains(p.name)) return false;
  insert_models(insert_part(p), m);
  tx.commit();
  return true;
}

void PartsDb::set_models(const std::string& name, const TaughtModels& m) {
  validate(name, m);
  sqlite::Transaction tx(c_);
  sqlite::Statement s(c_, "SELECT id FROM parts WHERE name = ?1");
  s.bind_text(1, name);
  if (!s.step()) throw InputError(quoted(name) + ": no such part in " + path());
  insert_models(s.int64(0), m);
  tx.commit();
}

void PartsDb::set_shape(const std::string& name, const PartShape& shape) {
  sqlite::Transaction tx(c_);
  sqlite::Statement q(c_, "SELECT id, width_um FROM parts WHERE name = ?1");
  q.bind_text(1, name);
  if (!q.step()) throw InputError(quoted(name) + ": no such part in " + path());
  validate(name, shape, q.real(1));
  sqlite::Statement s(c_, "UPDATE parts SET height_um = ?1, lead_height_um = ?2, lead_span_um = ?3 WHERE id = ?4");
  s.bind(1, shape.height_um).bind(2, shape.lead_height_um).bind(3, shape.lead_span_um).bind(4, q.int64(0));
  s.run();
  tx.commit();
}

void PartsDb::remove(const std::string& name) {
  sqlite::Transaction tx(c_);
  sqlite::Statement s(c_, "SELECT id FROM parts WHERE name = ?1");
  s.bind_text(1, name);
  if (!s.step()) throw InputError(quoted(name) + ": no such part in " + path());
  const int64_t id = s.int64(0);
  // Explicitly, as well as by the foreign key's cascade, so a file written
  // by a connection without foreign keys keeps no orphans either.
  sqlite::Statement m(c_, "DELETE FROM part_models WHERE part_id = ?1");
  m.bind(1, id).run();
  sqlite::Statement p(c_, "DELETE FROM parts WHERE id = ?1");
  p.bind(1, id).run();
  tx.commit();
}

bool PartsDb::contains(const std::string& name) const {
  sqlite::Statement s(c_, "SELECT 1 FROM parts WHERE name = ?1");
  s.bind_text(1, name);
  return s.step();
}

std::optional<Part> PartsDb::find(const std::string& name) const {
  // One read transaction, so the part and its models are one snapshot even
  // while another process replaces the models.
  const sqlite::ReadSnapshot snapshot(c_);
  sqlite::Statement s(c_,
                      "SELECT id, name, description, length_um, width_um, created_utc, grasp_x_um, grasp_y_um, notes, "
                      "model_angle_deg, height_um, lead_height_um, lead_span_um FROM parts WHERE name = ?1");
  s.bind_text(1, name);
  if (!s.step()) return std::nullopt;
  Part p;
  const int64_t id = s.int64(0);
  p.name = s.text(1);
  p.description = s.text(2);
  p.size_um = {s.real(3), s.real(4)};
  p.created_utc = s.text(5);
  if (!s.is_null(6) && !s.is_null(7)) p.grasp_um = cv::Point2d(s.real(6), s.real(7));
  p.notes = s.text(8);
  const double angle = s.is_null(9) ? 0.0 : s.real(9);
  if (!s.is_null(10) && !s.is_null(11) && !s.is_null(12)) p.shape = PartShape{s.real(10), s.real(11), s.real(12)};
  sqlite::Statement m(c_,
                      "SELECT zoom, view_index, view_name, model, source_png, mask_png, model_width_px, "
                      "model_height_px, region_cx_px, region_cy_px, region_w_px, region_h_px, region_angle_deg, "
                      "offset_x_px, offset_y_px FROM part_models WHERE part_id = ?1 ORDER BY zoom");
  m.bind(1, id);
  TaughtModels t;
  t.angle_deg = angle;
  while (m.step()) {
    ViewModel v;
    v.zoom = m.real(0);
    v.view_index = int(m.int64(1));
    v.view_name = m.text(2);
    v.model_file = m.text(3);
    v.source_png = m.blob(4);
    v.mask_png = m.blob(5);
    v.model_size_px = {int(m.int64(6)), int(m.int64(7))};
    v.region_px = cv::RotatedRect(cv::Point2f(float(m.real(8)), float(m.real(9))),
                                  cv::Size2f(float(m.real(10)), float(m.real(11))), float(-m.real(12)));
    v.center_offset_px = {m.real(13), m.real(14)};
    t.views.push_back(std::move(v));
  }
  if (!t.views.empty()) p.models = std::move(t);
  return p;
}

Part PartsDb::get(const std::string& name) const {
  std::optional<Part> p = find(name);
  if (!p) throw InputError(quoted(name) + ": no such part in " + path());
  return *p;
}

std::vector<PartSummary> PartsDb::list() const {
  const sqlite::ReadSnapshot snapshot(c_);
  sqlite::Statement s(c_, "SELECT id, name, description, length_um, width_um, created_utc FROM parts ORDER BY name");
  sqlite::Statement z(c_, "SELECT zoom FROM part_models WHERE part_id = ?1 ORDER BY zoom");
  std::vector<PartSummary> out;
  while (s.step()) {
    PartSummary p;
    p.name = s.text(1);
    p.description = s.text(2);
    p.size_um = {s.real(3), s.real(4)};
    p.created_utc = s.text(5);
    z.reset();
    z.bind(1, s.int64(0));
    while (z.step()) p.zooms.push_back(z.real(0));
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace multiscope::db
