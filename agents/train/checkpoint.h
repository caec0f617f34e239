// Checkpoint files: a container of named binary sections, written atomically and verified on load.
// The trainer stores one section per object that has a Save(std::ostream&) ("td3", "replay",
// "rng.env", "mnemo", "loop", ...), so that a run continues exactly where it stopped.
//
// Format (version 1), every integer little-endian:
//   magic            8 bytes  "MNEMOCKP"
//   format version   u32      1
//   section count    u32      n
//   n times:         u32 name length L (1..255), L bytes of name, u64 size S, S bytes
//   checksum         u32      CRC-32 of every byte before it
// The checksum is the CRC-32 of zlib, PNG and Ethernet (polynomial 0x04C11DB7, reflected, initial
// and final XOR 0xFFFFFFFF: boost::crc_32_type). A CRC of degree 32 detects every error burst of up
// to 32 bits, so every single-byte corruption is caught; random damage passes with probability
// 2^-32. It guards against disk and copy damage, not against tampering.
//
// Writing: `path.tmp-<pid>` is written in full, fsync'ed, renamed over `path`, and the directory
// is fsync'ed, so that after a crash `path` is either the old file or the new one, never half of
// one. Any failure throws CheckpointIoError naming the path and the system's error text and
// removes the temporary file.
// Reading: magic, version, every size and the checksum are checked; a damaged file throws
// InvalidArgument("<path>: <what is wrong>").
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace mnemo::agents {

// An I/O failure (open, write, fsync, rename, read): what() names the path and strerror(errno).
class CheckpointIoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr std::uint32_t kCheckpointFormatVersion = 1;

struct CheckpointSection {
  std::string name;   // 1..255 bytes, unique within a checkpoint
  std::string bytes;  // whatever the object's Save wrote
};

// The sections of one checkpoint, in the order they were added (the order is kept in the file).
class Checkpoint {
 public:
  // Adds a section; InvalidArgument("checkpoint.section: ...") on an empty, overlong or duplicate
  // name.
  void Add(std::string name, std::string bytes);
  // Adds object.Save(stream)'s bytes.
  template <class T>
  void AddSaved(std::string name, const T& object) {
    std::ostringstream out(std::ios::binary);
    object.Save(out);
    Add(std::move(name), std::move(out).str());
  }

  bool Has(std::string_view name) const;
  // The bytes of section `name`; InvalidArgument naming it and listing the sections otherwise.
  const std::string& Get(std::string_view name) const;
  // object.Load(stream) over section `name`'s bytes; InvalidArgument if the object leaves bytes
  // unread (the section was written by something else).
  template <class T>
  void LoadInto(std::string_view name, T& object) const {
    std::istringstream in(Get(name), std::ios::binary);
    object.Load(in);
    RequireFullyRead(name, in);
  }

  const std::vector<CheckpointSection>& sections() const { return sections_; }

 private:
  void RequireFullyRead(std::string_view name, std::istream& in) const;
  std::vector<CheckpointSection> sections_;
};

// The file image (format above) and its inverse. `source` names the data in errors (a path).
std::string EncodeCheckpoint(const Checkpoint& checkpoint);
Checkpoint DecodeCheckpoint(std::string_view data, std::string_view source);

// Atomic write and verified read (see the top of this file).
void WriteCheckpointAtomically(const std::filesystem::path& path, const Checkpoint& checkpoint);
// The same for any bytes (the run's config.yaml): path.tmp-<pid>, fsync, rename, fsync the
// directory.
void WriteFileAtomically(const std::filesystem::path& path, std::string_view bytes);
Checkpoint ReadCheckpoint(const std::filesystem::path& path);

// The checkpoints of one run: DIR/checkpoints/ckpt-<step, 12 digits>.bin. Files with other names,
// among them the temporary files `*.tmp-<pid>` of an interrupted write, are ignored.
class CheckpointDirectory {
 public:
  explicit CheckpointDirectory(std::filesystem::path run_dir);

  const std::filesystem::path& dir() const { return dir_; }  // DIR/checkpoints
  // DIR/checkpoints/ckpt-000000012345.bin; InvalidArgument unless 0 <= step < 10^12.
  std::filesystem::path PathFor(std::int64_t step) const;

  // Creates the directory if needed and writes the checkpoint of `step` atomically.
  std::filesystem::path Write(std::int64_t step, const Checkpoint& checkpoint) const;

  struct Entry {
    std::int64_t step = 0;
    std::filesystem::path path;
  };
  // Every well-named checkpoint, by increasing step (not verified). Empty if there is no directory.
  std::vector<Entry> List() const;

  struct Loaded {
    Entry entry;
    Checkpoint checkpoint;
  };
  // The highest-step checkpoint that reads and verifies. Each file that does not is skipped and
  // reported in `skipped` ("<path>: <reason>") when given. nullopt if none is valid.
  std::optional<Loaded> Latest(std::vector<std::string>* skipped = nullptr) const;

  // Deletes all but the `keep` highest-step checkpoints (by name; the trainer prunes right after
  // a successful write, so the newest is valid) and returns the deleted paths. keep >= 1.
  std::vector<std::filesystem::path> Prune(int keep) const;

  // The checkpoint `mnemo eval` reads: `chosen` if not empty (ReadCheckpoint), else Latest();
  // InvalidArgument "<run_dir>: no valid checkpoint in <dir>" if there is none.
  Loaded ChosenOrLatest(const std::filesystem::path& chosen) const;

 private:
  std::filesystem::path run_dir_;
  std::filesystem::path dir_;
};

}  // namespace mnemo::agents
