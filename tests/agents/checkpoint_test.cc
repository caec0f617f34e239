// Checkpoint files (agents/train/checkpoint.h): the round trip, detection of every single-byte
// corruption and of every truncation, atomic writes that leave no half file, and the directory
// helper's choice of the newest valid checkpoint.
#include "agents/train/checkpoint.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "core/errors.h"
#include "core/rng.h"
#include "tests/agents/scratch_dir.h"

namespace mnemo::agents {
namespace {

namespace fs = std::filesystem;

using testing::ScratchDir;

std::string ReadBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}
void WriteBytes(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << bytes;
}

Checkpoint SmallCheckpoint() {
  Checkpoint c;
  c.Add("td3", std::string("\x00\x01\x02weights", 10));
  c.Add("rng.env", "state");
  c.Add("empty", "");
  return c;
}

// Something with Save/Load, as the trainer's objects have.
struct Counter {
  std::int64_t value = 0;
  void Save(std::ostream& out) const { out << value << ' '; }
  void Load(std::istream& in) {
    in >> value;
    in.get();
  }
};

TEST(Checkpoint, RoundTripKeepsEverySectionAndItsOrder) {
  ScratchDir dir("ckpt_roundtrip");
  Checkpoint c = SmallCheckpoint();
  Rng rng(7);
  rng.Uniform01();
  c.Add("rng.train", rng.Save());
  Counter counter{123456789};
  c.AddSaved("loop", counter);
  const fs::path path = dir.path() / "a.bin";
  WriteCheckpointAtomically(path, c);
  const Checkpoint back = ReadCheckpoint(path);
  ASSERT_EQ(back.sections().size(), c.sections().size());
  for (std::size_t i = 0; i < c.sections().size(); ++i) {
    EXPECT_EQ(back.sections()[i].name, c.sections()[i].name);
    EXPECT_EQ(back.sections()[i].bytes, c.sections()[i].bytes);
  }
  Counter loaded;
  back.LoadInto("loop", loaded);
  EXPECT_EQ(loaded.value, counter.value);
  Rng restored(0);
  restored.Restore(back.Get("rng.train"));
  EXPECT_EQ(restored.Next(), rng.Next());
}

TEST(Checkpoint, SectionNamesAreCheckedAndMissingSectionsNamed) {
  Checkpoint c;
  c.Add("a", "1");
  EXPECT_THROW(c.Add("a", "2"), InvalidArgument);
  EXPECT_THROW(c.Add("", "2"), InvalidArgument);
  EXPECT_THROW(c.Add(std::string(256, 'x'), "2"), InvalidArgument);
  try {
    c.Get("replay");
    ADD_FAILURE() << "no throw";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("replay"), std::string::npos) << e.what();
  }
}

TEST(Checkpoint, EverySingleByteCorruptionIsDetected) {
  const std::string image = EncodeCheckpoint(SmallCheckpoint());
  ASSERT_NO_THROW(DecodeCheckpoint(image, "small.bin"));
  for (std::size_t i = 0; i < image.size(); ++i) {
    for (int flip : {0x01, 0x80, 0xFF}) {
      std::string bad = image;
      bad[i] = static_cast<char>(bad[i] ^ flip);
      try {
        DecodeCheckpoint(bad, "small.bin");
        ADD_FAILURE() << "byte " << i << " xor " << flip << " not detected";
      } catch (const InvalidArgument& e) {
        EXPECT_EQ(std::string(e.what()).rfind("small.bin: ", 0), 0u) << e.what();
      }
    }
  }
}

TEST(Checkpoint, TruncationAtEveryLengthIsDetected) {
  ScratchDir dir("ckpt_truncate");
  const std::string image = EncodeCheckpoint(SmallCheckpoint());
  const fs::path path = dir.path() / "t.bin";
  for (std::size_t n = 0; n < image.size(); ++n) {
    WriteBytes(path, image.substr(0, n));
    try {
      ReadCheckpoint(path);
      ADD_FAILURE() << "truncation to " << n << " of " << image.size() << " bytes not detected";
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    }
  }
  // and an appended byte
  WriteBytes(path, image + "x");
  EXPECT_THROW(ReadCheckpoint(path), InvalidArgument);
}

TEST(Checkpoint, ErrorsSayWhatIsWrong) {
  const std::string image = EncodeCheckpoint(SmallCheckpoint());
  auto message = [](const std::string& data) {
    try {
      DecodeCheckpoint(data, "f.bin");
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  std::string bad_magic = image;
  bad_magic[0] = 'X';
  EXPECT_NE(message(bad_magic).find("not a Mnemo checkpoint"), std::string::npos);
  std::string bad_version = image;
  bad_version[8] = 9;
  EXPECT_NE(message(bad_version).find("version 9"), std::string::npos);
  std::string bad_payload = image;
  // inside the first section's bytes (after the 16-byte header, its 4-byte name length, "td3" and
  // its 8-byte size): the structure is intact, only the CRC sees it
  bad_payload[16 + 4 + 3 + 8 + 2] ^= 1;
  EXPECT_NE(message(bad_payload).find("checksum mismatch"), std::string::npos);
  EXPECT_NE(message(image.substr(0, 10)).find("truncated"), std::string::npos);
}

TEST(Checkpoint, WriteReplacesTheOldFileAndLeavesNoTemporary) {
  ScratchDir dir("ckpt_replace");
  const fs::path path = dir.path() / "c.bin";
  Checkpoint first;
  first.Add("loop", "one");
  WriteCheckpointAtomically(path, first);
  Checkpoint second;
  second.Add("loop", "two");
  WriteCheckpointAtomically(path, second);
  EXPECT_EQ(ReadCheckpoint(path).Get("loop"), "two");
  int files = 0;
  for (const auto& item : fs::directory_iterator(dir.path())) {
    ++files;
    EXPECT_EQ(item.path().filename(), "c.bin");
  }
  EXPECT_EQ(files, 1);
}

// Throws CheckpointIoError naming `path` and `reason`, and leaves nothing at `path`.
void ExpectWriteFails(const fs::path& path, const std::string& reason) {
  try {
    WriteCheckpointAtomically(path, SmallCheckpoint());
    ADD_FAILURE() << "no throw writing " << path;
  } catch (const CheckpointIoError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(reason), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(path));
}

TEST(Checkpoint, WriteIntoUnwritableDirectoryThrowsNamingThePath) {
  ScratchDir dir("ckpt_unwritable");
  // a "directory" that is a regular file: fails for every user, root included
  WriteBytes(dir.path() / "file", "x");
  ExpectWriteFails(dir.path() / "file" / "c.bin", "Not a directory");
  ExpectWriteFails(dir.path() / "missing" / "c.bin", "No such file or directory");
  // a directory without write permission (root ignores permissions, so only for other users)
  if (::geteuid() != 0) {
    const fs::path locked = dir.path() / "locked";
    fs::create_directories(locked);
    fs::permissions(locked, fs::perms::owner_read | fs::perms::owner_exec);
    ExpectWriteFails(locked / "c.bin", "Permission denied");
    fs::permissions(locked, fs::perms::owner_all);
    EXPECT_TRUE(fs::is_empty(locked));
  }
}

TEST(CheckpointDirectory, NamesCheckpointsByTwelveDigitStep) {
  CheckpointDirectory d("/run");
  EXPECT_EQ(d.PathFor(12345), fs::path("/run/checkpoints/ckpt-000000012345.bin"));
  EXPECT_EQ(d.PathFor(0), fs::path("/run/checkpoints/ckpt-000000000000.bin"));
  EXPECT_THROW(d.PathFor(-1), InvalidArgument);
  EXPECT_THROW(d.PathFor(1'000'000'000'000), InvalidArgument);
}

TEST(CheckpointDirectory, LatestIgnoresTemporaryAndForeignFiles) {
  ScratchDir dir("ckpt_latest_tmp");
  CheckpointDirectory d(dir.path());
  EXPECT_FALSE(d.Latest().has_value());  // no directory yet
  Checkpoint c;
  c.Add("loop", "100");
  d.Write(100, c);
  // an interrupted write of a later step, and files that are not checkpoints
  WriteBytes(d.PathFor(200).string() + ".tmp-4242", "half");
  WriteBytes(d.dir() / "notes.txt", "x");
  WriteBytes(d.dir() / "ckpt-12.bin", "x");
  std::vector<std::string> skipped;
  const auto latest = d.Latest(&skipped);
  ASSERT_TRUE(latest.has_value());
  EXPECT_EQ(latest->entry.step, 100);
  EXPECT_EQ(latest->checkpoint.Get("loop"), "100");
  EXPECT_TRUE(skipped.empty());
  ASSERT_EQ(d.List().size(), 1u);
}

TEST(CheckpointDirectory, LatestSkipsACorruptNewestFileAndReportsIt) {
  ScratchDir dir("ckpt_latest_corrupt");
  CheckpointDirectory d(dir.path());
  for (std::int64_t step : {100, 200, 300}) {
    Checkpoint c;
    c.Add("loop", std::to_string(step));
    d.Write(step, c);
  }
  std::string bytes = ReadBytes(d.PathFor(300));
  bytes[bytes.size() / 2] ^= 0x10;
  WriteBytes(d.PathFor(300), bytes);
  std::vector<std::string> skipped;
  const auto latest = d.Latest(&skipped);
  ASSERT_TRUE(latest.has_value());
  EXPECT_EQ(latest->entry.step, 200);
  EXPECT_EQ(latest->checkpoint.Get("loop"), "200");
  ASSERT_EQ(skipped.size(), 1u);
  EXPECT_NE(skipped[0].find(d.PathFor(300).string()), std::string::npos) << skipped[0];
}

TEST(CheckpointDirectory, PruneKeepsTheNewest) {
  ScratchDir dir("ckpt_prune");
  CheckpointDirectory d(dir.path());
  for (std::int64_t step : {5, 1000, 20, 300}) {
    Checkpoint c;
    c.Add("loop", std::to_string(step));
    d.Write(step, c);
  }
  const auto removed = d.Prune(2);
  EXPECT_EQ(removed.size(), 2u);
  const auto left = d.List();
  ASSERT_EQ(left.size(), 2u);
  EXPECT_EQ(left[0].step, 300);
  EXPECT_EQ(left[1].step, 1000);
  EXPECT_THROW(d.Prune(0), InvalidArgument);
}

}  // namespace
}  // namespace mnemo::agents
