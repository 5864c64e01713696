#pragma once
// The parts database: what the system knows about each part (name, physical
// size, grasp point, notes) and, per view magnification, the matcher model
// taught for it, with the frame it was cut from, its region and mask.
//
//   db::PartsDb parts = db::PartsDb::open("parts.sqlite");
//   parts.add({.name = "IC", .size_um = {1200, 600}});
//   parts.set_models("IC", db::teach_from_view(frames, views, 0, roi_px, {1200, 600}));
//   track::TargetModel m = db::to_target_model(parts.get("IC"), views);
//
// One SQLite file (docs/db.md); any number of processes may read it while
// one writes (WAL). Every write is one transaction: a failed call leaves the
// file as it was. A PartsDb is one connection, for one thread at a time;
// threads that need the database at once open one each.
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "multiscope/db/sqlite.h"

namespace multiscope::db {

// One view's model of a part.
struct ViewModel {
  int view_index = 0;  // camera index in the rig it was taught on
  std::string view_name{};
  double zoom = 1.0;         // the view's magnification: the key of a part's models
  std::string model_file{};  // the matcher's model file (docs/match.md)
  std::string source_png{};  // the view's whole frame the model was cut from
  std::string mask_png{};    // the model's mask, 255 = model pixel
  cv::Size model_size_px{};
  cv::RotatedRect region_px{};     // the taught region in this view (cv::RotatedRect: clockwise angle)
  cv::Point2d center_offset_px{};  // the part's centre relative to the model's centre
};

// A part's models, as teaching makes them.
struct TaughtModels {
  double angle_deg = 0;            // the part's world angle (ccw) in the taught frames
  std::vector<ViewModel> views{};  // ascending zoom, one per view that could be taught
};

// What assembly needs beyond the size (length x body width): the part's heights over the plate and the span
// across its leads (its outline's width; the body's width where it has none).
struct PartShape {
  double height_um = 0;       // its top
  double lead_height_um = 0;  // the leads' top (0: no leads)
  double lead_span_um = 0;    // across the leads, at least the body's width
};

struct NewPart {
  std::string name{};
  std::string description{};
  cv::Size2d size_um{};                   // length x width
  std::optional<cv::Point2d> grasp_um{};  // in the part frame: body centre = (0, 0), x along the length
  std::string notes{};
  std::optional<PartShape> shape{};
};

struct Part {
  std::string name{};
  std::string description{};
  cv::Size2d size_um{};
  std::string created_utc{};  // ISO 8601
  std::optional<cv::Point2d> grasp_um{};
  std::string notes{};
  std::optional<PartShape> shape{};      // empty until measured
  std::optional<TaughtModels> models{};  // empty until taught
};

// What `list` shows: a part without its models' bytes.
struct PartSummary {
  std::string name{};
  std::string description{};
  cv::Size2d size_um{};
  std::string created_utc{};
  std::vector<double> zooms{};  // of its models, ascending
};

class PartsDb {
 public:
  enum class Access { read_write, read_write_existing, read_only };
  // read_write creates the file when it is missing; the others need it to
  // exist, and read_only never writes. Throws InputError naming the file when it is not
  // a parts database, is corrupt, or has a newer schema than this build.
  static PartsDb open(const std::string& path, Access access = Access::read_write);

  const std::string& path() const { return c_.path(); }
  int schema_version() const { return version_; }

  // Throws InputError for a duplicate or empty name, or a non-positive size.
  void add(const NewPart& part);
  // Adds the part with its models unless a part of that name exists (then
  // nothing changes); true when it was added. One transaction, so two
  // processes doing this at once make one part.
  bool add_if_missing(const NewPart& part, const TaughtModels& models);
  // Replaces the part's models (InputError: unknown part, no models).
  void set_models(const std::string& name, const TaughtModels& models);
  // Sets the part's heights and lead span (InputError: unknown part, a bad shape).
  void set_shape(const std::string& name, const PartShape& shape);
  void remove(const std::string& name);  // InputError: unknown part

  bool contains(const std::string& name) const;
  std::optional<Part> find(const std::string& name) const;
  Part get(const std::string& name) const;  // InputError: unknown part
  std::vector<PartSummary> list() const;    // by name

  // The connection itself, for transactions spanning several calls.
  sqlite::Connection& connection() { return c_; }

 private:
  PartsDb(sqlite::Connection c, int version) : c_(std::move(c)), version_(version) {}
  int64_t insert_part(const NewPart& part);
  void insert_models(int64_t part_id, const TaughtModels& models);
  mutable sqlite::Connection c_;  // reads open read transactions on it
  int version_ = 0;
};

}  // namespace multiscope::db
