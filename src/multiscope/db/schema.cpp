#include "multiscope/db/schema.h"

#include <algorithm>
#include <cstdio>

#include "multiscope/common/error.h"

namespace multiscope::db {

const std::vector<std::string>& migration_steps() {
  static const std::vector<std::string> steps = {
      // 0 -> 1: parts and one model per view magnification.
      R"sql(
CREATE TABLE parts (
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL UNIQUE,
  description TEXT NOT NULL DEFAULT '',
  length_um REAL NOT NULL CHECK (length_um > 0),
  width_um REAL NOT NULL CHECK (width_um > 0),
  created_utc TEXT NOT NULL,
  model_angle_deg REAL
);
CREATE TABLE part_models (
  part_id INTEGER NOT NULL REFERENCES parts(id) ON DELETE CASCADE,
  zoom REAL NOT NULL CHECK (zoom > 0),
  view_index INTEGER NOT NULL,
  view_name TEXT NOT NULL,
  model TEXT NOT NULL,
  source_png BLOB NOT NULL,
  mask_png BLOB NOT NULL,
  model_width_px INTEGER NOT NULL,
  model_height_px INTEGER NOT NULL,
  region_cx_px REAL NOT NULL,
  region_cy_px REAL NOT NULL,
  region_w_px REAL NOT NULL,
  region_h_px REAL NOT NULL,
  region_angle_deg REAL NOT NULL,
  offset_x_px REAL NOT NULL,
  offset_y_px REAL NOT NULL,
  PRIMARY KEY (part_id, zoom)
);
)sql",
      // 1 -> 2: what handling needs: where to grasp the part, and notes.
      R"sql(
ALTER TABLE parts ADD COLUMN grasp_x_um REAL;
ALTER TABLE parts ADD COLUMN grasp_y_um REAL;
ALTER TABLE parts ADD COLUMN notes TEXT NOT NULL DEFAULT '';
)sql",
      // 2 -> 3: what assembly needs: the part's heights and the span of its leads.
      R"sql(
ALTER TABLE parts ADD COLUMN height_um REAL;
ALTER TABLE parts ADD COLUMN lead_height_um REAL;
ALTER TABLE parts ADD COLUMN lead_span_um REAL;
)sql",
  };
  return steps;
}

namespace {

struct FileState {
  int64_t application_id = 0, version = 0, objects = 0;
};

FileState read_state(const sqlite::Connection& c) {
  FileState s;
  // The first read of the header: a file that is not SQLite fails here.
  s.application_id = c.query_int("PRAGMA application_id");
  s.version = c.query_int("PRAGMA user_version");
  s.objects = c.query_int("SELECT count(*) FROM sqlite_master");
  return s;
}

// Throws unless the file is ours or empty; returns true when it is empty.
bool check_ours(const sqlite::Connection& c, const FileState& s) {
  if (s.application_id == kApplicationId) {
    if (s.version > kSchemaVersion)
      throw InputError(c.path() + ": parts database schema version " + std::to_string(s.version) +
                       " is newer than this build reads (" + std::to_string(kSchemaVersion) + ")");
    return false;
  }
  if (s.application_id == 0 && s.objects == 0 && s.version == 0) return true;
  char id[16];
  std::snprintf(id, sizeof id, "0x%08x", unsigned(uint32_t(s.application_id)));
  throw InputError(c.path() + ": not a parts database (an SQLite file of another application, application id " + id +
                   ")");
}

}  // namespace

int prepare_schema(sqlite::Connection& c, int target_version) {
  if (target_version < 1 || target_version > kSchemaVersion)
    throw InputError("parts database: schema version " + std::to_string(target_version) + " does not exist");
  FileState s = read_state(c);
  check_ours(c, s);
  {
    // Structure only (pages, b-trees, overflow chains): cheap for a parts
    // database and turns a damaged file into an error now, not mid-task.
    sqlite::Statement q(c, "PRAGMA quick_check(1)");
    const std::string verdict = q.step() ? q.text(0) : "no answer";
    if (verdict != "ok") throw InputError(c.path() + ": corrupt database file (" + verdict + ")");
  }
  if (c.read_only()) {
    if (s.version < target_version)
      throw InputError(c.path() + ": parts database schema version " + std::to_string(s.version) + " is older than " +
                       std::to_string(target_version) + "; open it for writing once to migrate");
    c.exec("PRAGMA foreign_keys = ON");
    return int(s.version);
  }
  // WAL: readers keep their snapshot while one writer appends; persistent in the file.
  c.exec("PRAGMA journal_mode = WAL");
  c.exec("PRAGMA foreign_keys = ON");
  if (s.version >= target_version) return int(s.version);
  sqlite::Transaction tx(c);
  s = read_state(c);  // another process may have migrated it meanwhile
  const bool fresh = check_ours(c, s);
  if (fresh) c.exec("PRAGMA application_id = " + std::to_string(kApplicationId));
  for (int64_t v = s.version; v < target_version; ++v) c.exec(migration_steps()[size_t(v)]);
  if (s.version < target_version) c.exec("PRAGMA user_version = " + std::to_string(target_version));
  tx.commit();
  return std::max(int(s.version), target_version);
}

}  // namespace multiscope::db
