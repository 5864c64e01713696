// Readers keep reading while one connection, or another process, writes.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include "db_test_util.h"
#include "multiscope/common/error.h"
#include "multiscope/db/parts_db.h"
#include "multiscope/db/sqlite.h"
#include "multiscope/db/teach_part.h"

namespace multiscope::db {
namespace {

using Concurrency = testing::ScratchDir;

std::vector<std::string> names(const PartsDb& db) {
  std::vector<std::string> out;
  for (const auto& p : db.list()) out.push_back(p.name);
  return out;
}

// In WAL mode a writer commits while a reader holds its snapshot open; with a
// rollback journal the commit would wait for the reader and fail.
TEST_F(Concurrency, AWriterCommitsWhileAReaderHoldsItsSnapshot) {
  const std::string path = file("p.sqlite");
  PartsDb writer = PartsDb::open(path);
  writer.add({.name = "A", .size_um = {10, 10}});
  PartsDb reader = PartsDb::open(path, PartsDb::Access::read_only);

  writer.connection().exec("BEGIN IMMEDIATE");
  writer.add({.name = "B", .size_um = {20, 20}});           // inside the open write transaction
  EXPECT_EQ(names(reader), std::vector<std::string>{"A"});  // not blocked, and nothing uncommitted
  {
    const sqlite::ReadSnapshot snapshot(reader.connection());
    EXPECT_EQ(names(reader), std::vector<std::string>{"A"});
    EXPECT_NO_THROW(writer.connection().exec("COMMIT"));
    EXPECT_EQ(names(reader), std::vector<std::string>{"A"});  // the snapshot stays as it was
  }
  EXPECT_EQ(names(reader), (std::vector<std::string>{"A", "B"}));
  // A second writer waits for the first (busy timeout) instead of failing.
  PartsDb other = PartsDb::open(path);
  EXPECT_THROW(reader.add({.name = "C", .size_um = {1, 1}}), InputError);  // read-only
  other.add({.name = "C", .size_um = {1, 1}});
  EXPECT_EQ(names(writer).size(), 3u);
}

void write_char(int fd, char c) { ASSERT_EQ(write(fd, &c, 1), 1); }
char read_char(int fd) {
  char c = 0;
  return read(fd, &c, 1) == 1 ? c : '?';
}

// The child writes parts with models, each in a transaction; in the first
// phase it stops inside each transaction and again after its commit, so the
// parent reads while the write is open and commits under its snapshot; in
// the second it writes freely while the parent reads as fast as it can.
TEST_F(Concurrency, AChildProcessWritesWhileWeRead) {
  const std::string path = file("p.sqlite");
  TaughtModels models;
  {
    const sim::MicroscopeSimulator sim(sim::optics_preset("paper"), sim::default_scene(4));
    models = teach_from_region_um("IC", sim.render({0, 0}, 0), sim.true_views(),
                                  testing::ic_region_um(sim.scene().parts[0]), {1200, 600});
    PartsDb::open(path);  // created before the fork: no connection crosses it
  }
  ASSERT_EQ(models.views.size(), 3u);
  constexpr int kLockstep = 5, kFree = 40;
  int to_parent[2], to_child[2];
  ASSERT_EQ(pipe(to_parent), 0);
  ASSERT_EQ(pipe(to_child), 0);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    int code = 0;
    try {
      PartsDb db = PartsDb::open(path);
      for (int i = 0; i < kLockstep + kFree; ++i) {
        const bool lockstep = i < kLockstep;
        if (lockstep) db.connection().exec("BEGIN IMMEDIATE");
        db.add_if_missing({.name = "part" + std::to_string(100 + i), .size_um = {1200, 600}}, models);
        if (lockstep) {
          char c = 'w';
          if (write(to_parent[1], &c, 1) != 1 || read(to_child[0], &c, 1) != 1) _exit(4);
          db.connection().exec("COMMIT");
          c = 'c';
          if (write(to_parent[1], &c, 1) != 1) _exit(4);
        }
      }
    } catch (const std::exception&) {
      code = 3;
    }
    const char c = code ? 'x' : 'd';
    if (write(to_parent[1], &c, 1) != 1) code = 4;
    _exit(code);
  }
  PartsDb reader = PartsDb::open(path, PartsDb::Access::read_only);
  for (int i = 0; i < kLockstep; ++i) {
    ASSERT_EQ(read_char(to_parent[0]), 'w') << "child failed before its write " << i;
    {
      const sqlite::ReadSnapshot snapshot(reader.connection());
      EXPECT_EQ(reader.list().size(), size_t(i)) << "uncommitted part seen";
      write_char(to_child[1], 'g');
      ASSERT_EQ(read_char(to_parent[0]), 'c') << "the child's commit failed under our snapshot";
      EXPECT_EQ(reader.list().size(), size_t(i)) << "the snapshot changed";
    }
    EXPECT_EQ(reader.list().size(), size_t(i + 1));
  }
  // Free phase: every read must succeed, see whole parts only, never fewer than before.
  size_t last = kLockstep;
  int reads = 0, reads_mid_write = 0, child_status = -1;
  for (;;) {
    const auto all = reader.list();
    ++reads;
    EXPECT_GE(all.size(), last);
    last = all.size();
    if (last > size_t(kLockstep) && last < size_t(kLockstep + kFree)) ++reads_mid_write;
    for (const auto& p : all) ASSERT_EQ(p.zooms.size(), 3u) << p.name << " seen without all its models";
    if (!all.empty()) {
      const Part p = reader.get(all.back().name);
      ASSERT_TRUE(p.models);
      EXPECT_EQ(p.models->views[2].model_file, models.views[2].model_file);
    }
    if (last == size_t(kLockstep + kFree)) break;
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) {
      // It may have made its last commit between our read and this check:
      // then one more read sees every part, and it must have succeeded.
      child_status = status;
      if (reader.list().size() == size_t(kLockstep + kFree)) break;
      ADD_FAILURE() << "child ended early, status " << status;
      return;
    }
  }
  EXPECT_EQ(read_char(to_parent[0]), 'd');
  int status = child_status;
  if (status < 0) {
    ASSERT_EQ(waitpid(pid, &status, 0), pid);
  }
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
  std::cout << "[ figures  ] " << reads << " reads while the child wrote " << kFree << " parts, " << reads_mid_write
            << " of them between its first and last commit\n";
  EXPECT_GT(reads_mid_write, 0);
  for (int fd : {to_parent[0], to_parent[1], to_child[0], to_child[1]}) close(fd);
}

}  // namespace
}  // namespace multiscope::db
