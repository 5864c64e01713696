// Wire rules, the reply journal and key files, without processes.
#include "multiscope/net/protocol.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "multiscope/common/error.h"
#include "multiscope/net/curve_keys.h"
#include "multiscope/net/reply_store.h"

namespace multiscope::net {
namespace {

class TempDir {
 public:
  TempDir() {
    path_ = std::filesystem::temp_directory_path() /
            ("multiscope-net-unit-" + std::to_string(getpid()) + "-" + std::to_string(counter_++));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  const std::filesystem::path& path() const { return path_; }

 private:
  static inline int counter_ = 0;
  std::filesystem::path path_;
};

pb::Envelope valid_move() {
  pb::Envelope e;
  e.set_version(kProtocolVersion);
  e.set_command_id("c1");
  e.set_client("t");
  e.mutable_move_to()->set_x_um(5);
  return e;
}

TEST(Protocol, AValidEnvelopeParses) {
  const std::string bytes = serialize(valid_move());
  const ParsedRequest p = parse_request(bytes.data(), bytes.size());
  ASSERT_TRUE(p.envelope);
  EXPECT_EQ(p.envelope->move_to().x_um(), 5);
  EXPECT_EQ(payload_name(*p.envelope), "move_to");
}

TEST(Protocol, BadBytesGetTheErrorThatNamesThem) {
  const std::string garbage = "\xff\xff\xff\xff garbage";
  EXPECT_EQ(parse_request(garbage.data(), garbage.size()).error.code(), pb::MALFORMED);
  EXPECT_EQ(parse_request("", 0).error.code(), pb::MALFORMED);
  const std::string big(kMaxMessageBytes + 1, '\0');
  EXPECT_EQ(parse_request(big.data(), big.size()).error.code(), pb::OVERSIZED);
  pb::Envelope e = valid_move();
  e.set_version(0);  // a client that never set it
  std::string bytes = serialize(e);
  ParsedRequest p = parse_request(bytes.data(), bytes.size());
  EXPECT_EQ(p.error.code(), pb::UNSUPPORTED_VERSION);
  EXPECT_EQ(p.error.command_id(), "c1");
  e = valid_move();
  e.clear_command_id();
  bytes = serialize(e);
  EXPECT_EQ(parse_request(bytes.data(), bytes.size()).error.code(), pb::MISSING_COMMAND_ID);
  e = valid_move();
  e.clear_payload();
  bytes = serialize(e);
  EXPECT_EQ(parse_request(bytes.data(), bytes.size()).error.code(), pb::UNKNOWN_PAYLOAD);
  // A payload from a newer protocol (field number unknown here) is an unknown payload, not a crash.
  pb::Envelope no_payload = valid_move();
  no_payload.clear_payload();
  const std::string newer = serialize(no_payload) + std::string("\xfa\x06\x00", 3);  // field 111, empty message
  p = parse_request(newer.data(), newer.size());
  EXPECT_EQ(p.error.code(), pb::UNKNOWN_PAYLOAD);
}

TEST(Protocol, CommandIdsAreUnique) {
  const std::string a = new_command_id(), b = new_command_id();
  EXPECT_EQ(a.size(), 32u);
  EXPECT_NE(a, b);
}

TEST(ReplyStore, RepliesSurviveReopeningAndATornRecordIsDropped) {
  TempDir dir;
  const std::string path = (dir.path() / "replies.journal").string();
  {
    ReplyStore s(path, 8);
    pb::Reply r = ok_reply("a");
    r.mutable_position()->set_x_um(12.5);
    s.put(r);
    s.put(error_reply("b", pb::REFUSED, "outside"));
  }
  {
    // A crash in the middle of writing a record.
    std::ofstream f(path, std::ios::binary | std::ios::app);
    f.write("\x40\x00\x00\x00partial", 11);
  }
  ReplyStore s(path, 8);
  ASSERT_EQ(s.size(), 2u);
  ASSERT_TRUE(s.find("a"));
  EXPECT_DOUBLE_EQ(s.find("a")->position().x_um(), 12.5);
  EXPECT_EQ(s.find("b")->reason(), "outside");
  EXPECT_FALSE(s.find("c"));
  s.put(ok_reply("c"));
  ReplyStore again(path, 8);
  EXPECT_TRUE(again.find("c"));
  EXPECT_TRUE(again.find("a"));
}

TEST(ReplyStore, KeepsTheNewestCapacityRepliesAcrossCompaction) {
  TempDir dir;
  const std::string path = (dir.path() / "replies.journal").string();
  {
    ReplyStore s(path, 4);
    for (int i = 0; i < 23; ++i) s.put(ok_reply("id" + std::to_string(i)));
    EXPECT_EQ(s.size(), 4u);
  }
  ReplyStore s(path, 4);
  EXPECT_EQ(s.size(), 4u);
  for (int i = 19; i < 23; ++i) EXPECT_TRUE(s.find("id" + std::to_string(i))) << i;
  EXPECT_FALSE(s.find("id18"));
  // Compaction keeps the file small: at most twice the capacity in records.
  EXPECT_LT(std::filesystem::file_size(path), 200u);
}

TEST(ReplyStore, AForeignFileIsAnErrorNamingIt) {
  TempDir dir;
  const std::string path = (dir.path() / "notes.txt").string();
  std::ofstream(path) << "hello";
  try {
    ReplyStore s(path);
    FAIL() << "a foreign file was read as a journal";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
  }
}

TEST(CurveKeys, LibzmqHasCurveAndKeyFilesRoundTrip) {
  ASSERT_TRUE(curve_available());
  TempDir dir;
  const KeyPair k = make_key_pair();
  EXPECT_EQ(k.public_z85.size(), 40u);
  EXPECT_EQ(public_key_of(k.secret_z85), k.public_z85);
  const KeyFiles f = save_key_files(k, dir.path().string(), "node");
  const KeyPair back = load_key_file(f.secret_file);
  EXPECT_EQ(back.public_z85, k.public_z85);
  EXPECT_EQ(back.secret_z85, k.secret_z85);
  const KeyPair pub = load_key_file(f.public_file);
  EXPECT_EQ(pub.public_z85, k.public_z85);
  EXPECT_TRUE(pub.secret_z85.empty());
  const auto perms = std::filesystem::status(f.secret_file).permissions();
  EXPECT_EQ(perms & (std::filesystem::perms::group_all | std::filesystem::perms::others_all),
            std::filesystem::perms::none);
  // A pair whose halves do not belong together is refused.
  const KeyPair other = make_key_pair();
  std::ofstream(dir.path() / "mixed.key") << "public = " << other.public_z85 << "\nsecret = " << k.secret_z85 << "\n";
  EXPECT_THROW(load_key_file((dir.path() / "mixed.key").string()), InputError);
  EXPECT_THROW(check_z85_key("short", "key"), InputError);
}

}  // namespace
}  // namespace multiscope::net
