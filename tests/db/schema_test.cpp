// The schema: version, application id, migrations, and files that are not ours.
#include "multiscope/db/schema.h"

#include <gtest/gtest.h>

#include "db_test_util.h"
#include "multiscope/common/error.h"
#include "multiscope/db/parts_db.h"
#include "multiscope/db/sqlite.h"

namespace multiscope::db {
namespace {

using sqlite::Connection;
using Schema = testing::ScratchDir;

std::string text_of(Connection& c, const std::string& sql) {
  sqlite::Statement s(c, sql);
  return s.step() ? s.text(0) : "";
}

// The error message of `f`, or "" when it throws nothing.
template <class F>
std::string input_error(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(SchemaSteps, OneStepPerVersion) { EXPECT_EQ(migration_steps().size(), size_t(kSchemaVersion)); }

TEST_F(Schema, AFreshFileGetsTheCurrentSchemaOurIdAndWal) {
  const std::string path = file("fresh.sqlite");
  {
    const PartsDb db = PartsDb::open(path);
    EXPECT_EQ(db.schema_version(), kSchemaVersion);
  }
  Connection c(path, Connection::Mode::read_only);
  EXPECT_EQ(c.query_int("PRAGMA application_id"), kApplicationId);
  EXPECT_EQ(c.query_int("PRAGMA user_version"), kSchemaVersion);
  EXPECT_EQ(text_of(c, "PRAGMA journal_mode"), "wal");
  EXPECT_EQ(c.query_int("SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name IN ('parts', 'part_models')"),
            2);
}

TEST_F(Schema, AnEmptyFileBecomesADatabase) {
  const std::string path = file("empty.sqlite");
  testing::write_bytes(path, "");
  EXPECT_EQ(PartsDb::open(path).schema_version(), kSchemaVersion);
}

TEST_F(Schema, AVersion1FileIsMigratedKeepingItsParts) {
  const std::string path = file("v1.sqlite");
  {
    Connection c(path, Connection::Mode::read_write_create);
    EXPECT_EQ(prepare_schema(c, 1), 1);
    c.exec(
        "INSERT INTO parts (name, description, length_um, width_um, created_utc) "
        "VALUES ('chip', 'an old one', 1000, 500, '2020-01-02T03:04:05Z')");
    EXPECT_EQ(c.query_int("PRAGMA user_version"), 1);
    // Version 1 has no grasp point.
    EXPECT_NE(input_error([&] { c.exec("SELECT grasp_x_um FROM parts"); }), "");
  }
  // Read-only cannot migrate: a clear error, the file stays at version 1.
  const std::string ro = input_error([&] { PartsDb::open(path, PartsDb::Access::read_only); });
  EXPECT_NE(ro.find("older"), std::string::npos) << ro;
  EXPECT_NE(ro.find(path), std::string::npos) << ro;

  const PartsDb db = PartsDb::open(path);
  EXPECT_EQ(db.schema_version(), kSchemaVersion);
  const Part p = db.get("chip");
  EXPECT_EQ(p.description, "an old one");
  EXPECT_EQ(p.size_um, cv::Size2d(1000, 500));
  EXPECT_EQ(p.created_utc, "2020-01-02T03:04:05Z");
  EXPECT_FALSE(p.grasp_um);
  EXPECT_FALSE(p.shape);
  EXPECT_EQ(p.notes, "");
  EXPECT_FALSE(p.models);
  Connection c(path, Connection::Mode::read_only);
  EXPECT_EQ(c.query_int("PRAGMA user_version"), kSchemaVersion);
}

TEST_F(Schema, AFailedMigrationLeavesTheFileAtItsVersion) {
  const std::string path = file("v1_clash.sqlite");
  {
    Connection c(path, Connection::Mode::read_write_create);
    prepare_schema(c, 1);
    // A column of step 2 already there by hand: step 2's first ALTERs work,
    // its last fails; the transaction must undo the first ones too.
    c.exec("ALTER TABLE parts ADD COLUMN notes TEXT");
  }
  const std::string e = input_error([&] { PartsDb::open(path); });
  EXPECT_NE(e.find(path), std::string::npos) << e;
  Connection c(path, Connection::Mode::read_only);
  EXPECT_EQ(c.query_int("PRAGMA user_version"), 1);
  EXPECT_EQ(c.query_int("SELECT count(*) FROM pragma_table_info('parts') WHERE name = 'grasp_x_um'"), 0);
}

TEST_F(Schema, ANewerVersionIsRefused) {
  const std::string path = file("newer.sqlite");
  PartsDb::open(path);
  {
    Connection c(path, Connection::Mode::read_write_create);
    c.exec("PRAGMA user_version = " + std::to_string(kSchemaVersion + 1));
  }
  for (const auto access : {PartsDb::Access::read_write, PartsDb::Access::read_only}) {
    const std::string e = input_error([&] { PartsDb::open(path, access); });
    EXPECT_NE(e.find("newer"), std::string::npos) << e;
    EXPECT_NE(e.find(path), std::string::npos) << e;
  }
}

TEST_F(Schema, AFileThatIsNotSqliteIsAClearErrorAndUntouched) {
  const std::string path = file("notes.txt");
  const std::string bytes = "These are my notes, not a database.\n" + std::string(5000, 'x');
  testing::write_bytes(path, bytes);
  for (const auto access : {PartsDb::Access::read_write, PartsDb::Access::read_only}) {
    const std::string e = input_error([&] { PartsDb::open(path, access); });
    EXPECT_NE(e.find(path), std::string::npos) << e;
    EXPECT_NE(e.find("not a parts database"), std::string::npos) << e;
  }
  EXPECT_EQ(testing::read_bytes(path), bytes);
}

TEST_F(Schema, AnotherApplicationsSqliteFileIsAClearErrorAndUntouched) {
  for (const int64_t app_id : {int64_t(0), int64_t(0x12345678)}) {
    const std::string path = file("other_" + std::to_string(app_id) + ".sqlite");
    {
      Connection c(path, Connection::Mode::read_write_create);
      c.exec("CREATE TABLE parts (name TEXT); INSERT INTO parts VALUES ('theirs')");
      c.exec("PRAGMA application_id = " + std::to_string(app_id));
    }
    const std::string bytes = testing::read_bytes(path);
    const std::string e = input_error([&] { PartsDb::open(path); });
    EXPECT_NE(e.find(path), std::string::npos) << e;
    EXPECT_NE(e.find("another application"), std::string::npos) << e;
    EXPECT_EQ(testing::read_bytes(path), bytes);
    EXPECT_FALSE(testing::fs::exists(path + "-wal")) << "a foreign file was switched to WAL";
  }
}

TEST_F(Schema, ACorruptFileIsAClearError) {
  const std::string path = file("corrupt.sqlite");
  {
    PartsDb db = PartsDb::open(path);
    for (int i = 0; i < 20; ++i)
      db.add({.name = "part" + std::to_string(i), .description = std::string(300, 'd'), .size_um = {100.0 + i, 50}});
  }  // the last connection closing folds the WAL into the file
  const std::string good = testing::read_bytes(path);
  ASSERT_GT(good.size(), 3 * 4096u);
  ASSERT_FALSE(testing::fs::exists(path + "-wal"));
  // Pages 2 onwards overwritten with noise: the header is fine, the b-trees are not.
  std::string bad = good;
  cv::RNG rng(7);
  for (size_t i = 4096; i < bad.size(); ++i) bad[i] = char(rng.uniform(0, 256));
  testing::write_bytes(path, bad);
  const std::string e = input_error([&] {
    const PartsDb db = PartsDb::open(path, PartsDb::Access::read_only);
    db.list();
  });
  EXPECT_NE(e.find(path), std::string::npos) << e;
  EXPECT_NE(e.find("corrupt"), std::string::npos) << e;
  // A truncated file: half of it.
  testing::write_bytes(path, good.substr(0, good.size() / 2));
  const std::string t = input_error([&] {
    const PartsDb db = PartsDb::open(path);
    db.list();
  });
  EXPECT_NE(t.find(path), std::string::npos) << t;
  // A damaged header.
  std::string head = good;
  for (size_t i = 0; i < 16; ++i) head[i] = 'z';
  testing::write_bytes(path, head);
  const std::string h = input_error([&] { PartsDb::open(path); });
  EXPECT_NE(h.find("not a parts database"), std::string::npos) << h;
}

TEST_F(Schema, AMissingFileIsAnErrorUnlessCreating) {
  const std::string path = file("missing.sqlite");
  for (const auto access : {PartsDb::Access::read_only, PartsDb::Access::read_write_existing}) {
    const std::string e = input_error([&] { PartsDb::open(path, access); });
    EXPECT_NE(e.find("no such parts database"), std::string::npos) << e;
    EXPECT_FALSE(testing::fs::exists(path));
  }
  const std::string d = input_error([&] { PartsDb::open(dir_.string()); });
  EXPECT_NE(d.find("directory"), std::string::npos) << d;
}

}  // namespace
}  // namespace multiscope::db
