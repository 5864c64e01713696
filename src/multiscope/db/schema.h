#pragma once
// The parts database's schema and how files are brought up to it.
//
// A file is ours when its SQLite header carries our application id
// (PRAGMA application_id); its schema version is PRAGMA user_version. Each
// migration step takes version N to N+1; opening an older file for writing
// applies the missing steps in one transaction, so a file is never left
// half-migrated. A newer version than this build knows is refused.
#include <cstdint>
#include <string>
#include <vector>

#include "multiscope/db/sqlite.h"

namespace multiscope::db {

constexpr int32_t kApplicationId = 0x4d535044;  // "MSPD": multiscope parts database
constexpr int kSchemaVersion = 3;

// The SQL of step N -> N+1, for N = 0 .. kSchemaVersion-1 (docs/db.md).
const std::vector<std::string>& migration_steps();

// Checks that the connection's file is ours (or empty), sets WAL mode and
// foreign keys, checks the file's structure (PRAGMA quick_check) and migrates
// it to `target_version` (tests make older files with a lower target).
// Returns the file's schema version afterwards. Throws InputError naming the
// file for a foreign, corrupt or newer file, and for an older one opened
// read-only; a foreign file is not modified.
int prepare_schema(sqlite::Connection& c, int target_version = kSchemaVersion);

}  // namespace multiscope::db
