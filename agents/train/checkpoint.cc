#include "agents/train/checkpoint.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <boost/crc.hpp>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <fstream>
#include <system_error>

#include "core/errors.h"

namespace mnemo::agents {
namespace {

constexpr char kCheckpointMagic[8] = {'M', 'N', 'E', 'M', 'O', 'C', 'K', 'P'};
constexpr std::size_t kMaxNameLength = 255;
// magic + version + count (header) and the checksum (trailer)
constexpr std::size_t kHeaderBytes = sizeof kCheckpointMagic + 4 + 4;
constexpr std::size_t kTrailerBytes = 4;

std::uint32_t Crc32(std::string_view bytes) {
  boost::crc_32_type crc;
  crc.process_bytes(bytes.data(), bytes.size());
  return crc.checksum();
}

void PutU32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFFu));
}
void PutU64(std::string& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFFu));
}
std::uint64_t GetLittleEndian(std::string_view data, std::size_t at, int bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i)
    v |= static_cast<std::uint64_t>(static_cast<unsigned char>(data[at + i])) << (8 * i);
  return v;
}

std::string Hex32(std::uint32_t v) {
  char buf[16];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, 16);
  return "0x" + std::string(buf, r.ptr);
}

[[noreturn]] void ThrowIo(const std::string& what, const std::filesystem::path& path, int err) {
  throw CheckpointIoError(what + " " + path.string() + ": " + std::strerror(err));
}

void ValidateName(std::string_view name, std::size_t index) {
  const std::string field = "checkpoint.section[" + std::to_string(index) + "].name";
  if (name.empty()) ThrowInvalid(field, "must not be empty");
  if (name.size() > kMaxNameLength)
    ThrowInvalid(field, "must be at most " + std::to_string(kMaxNameLength) + " bytes (got " +
                            std::to_string(name.size()) + " bytes)");
}

// Writes all of `data` to fd, retrying partial writes and EINTR.
void WriteAll(int fd, std::string_view data, const std::filesystem::path& path) {
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      ThrowIo("cannot write", path, errno);
    }
    done += static_cast<std::size_t>(n);
  }
}

// Opens, fsyncs and closes a directory so that a rename inside it is durable.
void SyncDirectory(const std::filesystem::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) ThrowIo("cannot open directory", dir, errno);
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    ThrowIo("cannot fsync directory", dir, err);
  }
  ::close(fd);
}

// "ckpt-<12 digits>.bin" → the step; nullopt for any other name.
std::optional<std::int64_t> StepFromName(const std::string& name) {
  constexpr std::string_view kPrefix = "ckpt-", kSuffix = ".bin";
  constexpr std::size_t kDigits = 12;
  if (name.size() != kPrefix.size() + kDigits + kSuffix.size()) return std::nullopt;
  if (name.compare(0, kPrefix.size(), kPrefix) != 0) return std::nullopt;
  if (name.compare(kPrefix.size() + kDigits, kSuffix.size(), kSuffix) != 0) return std::nullopt;
  std::int64_t step = 0;
  for (std::size_t i = kPrefix.size(); i < kPrefix.size() + kDigits; ++i) {
    if (name[i] < '0' || name[i] > '9') return std::nullopt;
    step = step * 10 + (name[i] - '0');
  }
  return step;
}

}  // namespace

// ---- Checkpoint ------------------------------------------------------------------------------

void Checkpoint::Add(std::string name, std::string bytes) {
  ValidateName(name, sections_.size());
  if (Has(name)) ThrowInvalid("checkpoint.section", "duplicate name (got " + name + ")");
  sections_.push_back({std::move(name), std::move(bytes)});
}

bool Checkpoint::Has(std::string_view name) const {
  return std::any_of(sections_.begin(), sections_.end(),
                     [&](const CheckpointSection& s) { return s.name == name; });
}

const std::string& Checkpoint::Get(std::string_view name) const {
  for (const CheckpointSection& s : sections_)
    if (s.name == name) return s.bytes;
  std::string names;
  for (const CheckpointSection& s : sections_) names += (names.empty() ? "" : ", ") + s.name;
  ThrowInvalid("checkpoint.section",
               "no section named " + std::string(name) + " (sections: " + names + ")");
}

void Checkpoint::RequireFullyRead(std::string_view name, std::istream& in) const {
  if (in.peek() != std::char_traits<char>::eof())
    ThrowInvalid("checkpoint.section " + std::string(name),
                 "the loader left bytes unread (the section holds something else)");
}

// ---- The file image --------------------------------------------------------------------------

std::string EncodeCheckpoint(const Checkpoint& checkpoint) {
  std::size_t total = kHeaderBytes + kTrailerBytes;
  for (const CheckpointSection& s : checkpoint.sections())
    total += 4 + s.name.size() + 8 + s.bytes.size();
  std::string out;
  out.reserve(total);
  out.append(kCheckpointMagic, sizeof kCheckpointMagic);
  PutU32(out, kCheckpointFormatVersion);
  PutU32(out, static_cast<std::uint32_t>(checkpoint.sections().size()));
  for (const CheckpointSection& s : checkpoint.sections()) {
    PutU32(out, static_cast<std::uint32_t>(s.name.size()));
    out += s.name;
    PutU64(out, s.bytes.size());
    out += s.bytes;
  }
  PutU32(out, Crc32(out));  // over every byte before it
  return out;
}

Checkpoint DecodeCheckpoint(std::string_view data, std::string_view source) {
  const std::string where(source);
  auto fail = [&](const std::string& problem) -> void { ThrowInvalid(where, problem); };
  if (data.size() < kHeaderBytes + kTrailerBytes)
    fail("truncated: " + std::to_string(data.size()) + " bytes, a checkpoint has at least " +
         std::to_string(kHeaderBytes + kTrailerBytes));
  if (std::memcmp(data.data(), kCheckpointMagic, sizeof kCheckpointMagic) != 0)
    fail("not a Mnemo checkpoint (the file does not start with MNEMOCKP)");
  const auto version =
      static_cast<std::uint32_t>(GetLittleEndian(data, sizeof kCheckpointMagic, 4));
  if (version != kCheckpointFormatVersion)
    fail("checkpoint format version " + std::to_string(version) + ", this build reads version " +
         std::to_string(kCheckpointFormatVersion));
  const auto count =
      static_cast<std::uint32_t>(GetLittleEndian(data, sizeof kCheckpointMagic + 4, 4));
  const std::size_t body_end = data.size() - kTrailerBytes;  // where the checksum starts

  // Structure first (every size within the file), so that the message says what is wrong.
  Checkpoint checkpoint;
  std::size_t at = kHeaderBytes;
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::string which = "section " + std::to_string(i) + " of " + std::to_string(count);
    if (body_end - at < 4) fail("truncated: " + which + " has no name length");
    const std::uint64_t name_length = GetLittleEndian(data, at, 4);
    at += 4;
    if (name_length == 0 || name_length > kMaxNameLength)
      fail(which + ": name length " + std::to_string(name_length) + " is not in [1, " +
           std::to_string(kMaxNameLength) + "] (corrupt)");
    if (body_end - at < name_length + 8) fail("truncated: " + which + " ends inside its header");
    std::string name(data.substr(at, name_length));
    at += name_length;
    const std::uint64_t size = GetLittleEndian(data, at, 8);
    at += 8;
    if (body_end - at < size)
      fail("truncated or corrupt: " + which + " (" + name + ") claims " + std::to_string(size) +
           " bytes, " + std::to_string(body_end - at) + " remain before the checksum");
    std::string bytes(data.substr(at, size));
    at += size;
    if (checkpoint.Has(name)) fail(which + ": duplicate section name " + name + " (corrupt)");
    checkpoint.Add(std::move(name), std::move(bytes));
  }
  if (at != body_end)
    fail("corrupt: " + std::to_string(body_end - at) + " unexpected bytes after the last section");
  const auto stored = static_cast<std::uint32_t>(GetLittleEndian(data, body_end, 4));
  const std::uint32_t computed = Crc32(data.substr(0, body_end));
  if (stored != computed)
    fail("checksum mismatch (stored CRC-32 " + Hex32(stored) + ", computed " + Hex32(computed) +
         "): the file is corrupt");
  return checkpoint;
}

// ---- Atomic write, verified read -------------------------------------------------------------

void WriteCheckpointAtomically(const std::filesystem::path& path, const Checkpoint& checkpoint) {
  WriteFileAtomically(path, EncodeCheckpoint(checkpoint));
}

void WriteFileAtomically(const std::filesystem::path& path, std::string_view image) {
  std::filesystem::path tmp = path;
  tmp += ".tmp-" + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) ThrowIo("cannot create", tmp, errno);
  try {
    WriteAll(fd, image, tmp);
    if (::fsync(fd) != 0) ThrowIo("cannot fsync", tmp, errno);
  } catch (...) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throw;
  }
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    ThrowIo("cannot close", tmp, err);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    ThrowIo("cannot rename " + tmp.string() + " to", path, err);
  }
  const std::filesystem::path parent = path.has_parent_path() ? path.parent_path() : ".";
  SyncDirectory(parent);
}

Checkpoint ReadCheckpoint(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) ThrowIo("cannot open", path, errno);
  std::string data;
  char buf[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      ThrowIo("cannot read", path, err);
    }
    if (n == 0) break;
    data.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return DecodeCheckpoint(data, path.string());
}

// ---- CheckpointDirectory ---------------------------------------------------------------------

CheckpointDirectory::CheckpointDirectory(std::filesystem::path run_dir)
    : run_dir_(std::move(run_dir)), dir_(run_dir_ / "checkpoints") {}

CheckpointDirectory::Loaded CheckpointDirectory::ChosenOrLatest(
    const std::filesystem::path& chosen) const {
  if (!chosen.empty()) return Loaded{Entry{0, chosen}, ReadCheckpoint(chosen)};
  std::optional<Loaded> latest = Latest();
  if (!latest)
    throw InvalidArgument(
        fmt::format("{}: no valid checkpoint in {}", run_dir_.string(), dir_.string()));
  return std::move(*latest);
}

std::filesystem::path CheckpointDirectory::PathFor(std::int64_t step) const {
  constexpr std::int64_t kLimit = 1'000'000'000'000;  // 10^12: 12 digits
  if (step < 0 || step >= kLimit)
    ThrowInvalid("checkpoint.step", "must be in [0, 10^12) (got " + std::to_string(step) + ")");
  std::string digits = std::to_string(step);
  digits.insert(0, 12 - digits.size(), '0');
  return dir_ / ("ckpt-" + digits + ".bin");
}

std::filesystem::path CheckpointDirectory::Write(std::int64_t step,
                                                 const Checkpoint& checkpoint) const {
  const std::filesystem::path path = PathFor(step);
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec) throw CheckpointIoError("cannot create directory " + dir_.string() + ": " + ec.message());
  WriteCheckpointAtomically(path, checkpoint);
  return path;
}

std::vector<CheckpointDirectory::Entry> CheckpointDirectory::List() const {
  std::vector<Entry> entries;
  std::error_code ec;
  if (!std::filesystem::is_directory(dir_, ec)) return entries;
  for (const auto& item : std::filesystem::directory_iterator(dir_, ec)) {
    if (const auto step = StepFromName(item.path().filename().string()))
      entries.push_back({*step, item.path()});
  }
  if (ec) throw CheckpointIoError("cannot list " + dir_.string() + ": " + ec.message());
  std::sort(entries.begin(), entries.end(),
            [](const Entry& a, const Entry& b) { return a.step < b.step; });
  return entries;
}

std::optional<CheckpointDirectory::Loaded> CheckpointDirectory::Latest(
    std::vector<std::string>* skipped) const {
  std::vector<Entry> entries = List();
  for (auto it = entries.rbegin(); it != entries.rend(); ++it) {
    try {
      return Loaded{*it, ReadCheckpoint(it->path)};
    } catch (const InvalidArgument& e) {
      if (skipped != nullptr) skipped->push_back(e.what());
    } catch (const CheckpointIoError& e) {
      if (skipped != nullptr) skipped->push_back(e.what());
    }
  }
  return std::nullopt;
}

std::vector<std::filesystem::path> CheckpointDirectory::Prune(int keep) const {
  if (keep < 1)
    ThrowInvalid("train.checkpoint_keep", "must be >= 1 (got " + std::to_string(keep) + ")");
  std::vector<Entry> entries = List();
  std::vector<std::filesystem::path> removed;
  const std::size_t n = entries.size();
  for (std::size_t i = 0; i + static_cast<std::size_t>(keep) < n; ++i) {
    std::error_code ec;
    if (!std::filesystem::remove(entries[i].path, ec) && ec)
      throw CheckpointIoError("cannot remove " + entries[i].path.string() + ": " + ec.message());
    removed.push_back(entries[i].path);
  }
  return removed;
}

}  // namespace mnemo::agents
