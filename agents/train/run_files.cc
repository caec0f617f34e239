#include "agents/train/run_files.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include "core/errors.h"

namespace mnemo::agents::run_files {

namespace fs = std::filesystem;

bool EmptyApartFromProbe(const fs::path& dir) {
  const std::string tmp_prefix = std::string(kConfigFile) + ".tmp-";
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name != kWriteProbe && name.rfind(tmp_prefix, 0) != 0) return false;
  }
  return true;
}

std::uint64_t StreamSeed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

std::string Hex(double x) {
  return fmt::format("{:a}", x);
}

double FromHex(const std::string& text, const std::string& key) {
  char* end = nullptr;
  const double x = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0')
    throw InvalidArgument(fmt::format("checkpoint {}: not a number (got {})", key, text));
  return x;
}

std::int64_t FromInt(const std::string& text, const std::string& key) {
  char* end = nullptr;
  const long long x = std::strtoll(text.c_str(), &end, 10);
  if (end == text.c_str() || *end != '\0')
    throw InvalidArgument(fmt::format("checkpoint {}: not an integer (got {})", key, text));
  return x;
}

std::uint64_t FromUint(const std::string& text, const std::string& key) {
  char* end = nullptr;
  const unsigned long long x = std::strtoull(text.c_str(), &end, 10);
  if (end == text.c_str() || *end != '\0')
    throw InvalidArgument(fmt::format("checkpoint {}: not an integer (got {})", key, text));
  return x;
}

std::string Num(double x) {
  return std::isnan(x) ? std::string() : fmt::format("{}", x);
}

std::string Join(const std::vector<std::string>& fields) {
  std::string out;
  for (std::size_t i = 0; i < fields.size(); ++i) out += (i ? "," : "") + fields[i];
  return out;
}

double RecentReturn(const std::deque<double>& recent) {
  if (recent.empty()) return std::nan("");
  double s = 0.0;
  for (double r : recent) s += r;
  return s / static_cast<double>(recent.size());
}

std::string FormatDuration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const auto s = static_cast<long long>(seconds + 0.5);
  if (s >= 3600) return fmt::format("{}h{:02}m", s / 3600, (s / 60) % 60);
  if (s >= 60) return fmt::format("{}m{:02}s", s / 60, s % 60);
  return fmt::format("{}s", s);
}

std::optional<CheckpointDirectory::Loaded> StartingCheckpoint(
    const TrainRunOptions& run, const CheckpointDirectory& checkpoints) {
  std::optional<CheckpointDirectory::Loaded> loaded;
  if (run.resume) {
    std::vector<std::string> skipped;
    loaded = checkpoints.Latest(&skipped);
    if (run.progress)
      for (const std::string& s : skipped) *run.progress << "mnemo train: skipping " << s << "\n";
  } else if (run.force) {
    std::error_code ec;
    fs::remove_all(checkpoints.dir(), ec);
  }
  return loaded;
}

void RequireSameConfig(const Checkpoint& checkpoint,
                       const TrainConfig& config,
                       const TrainRunOptions& run,
                       const fs::path& checkpoint_path) {
  const std::string now = ToYaml(config);
  if (checkpoint.Get("config") == now) return;
  std::istringstream was(checkpoint.Get("config")), is(now);
  std::string a, b;
  int line = 0;
  while (std::getline(was, a) && std::getline(is, b) && a == b) ++line;
  throw InvalidArgument(fmt::format(
      "--resume: {} differs from the configuration {} was written with (resolved line {}: "
      "'{}' then, '{}' now); start a new run instead",
      (run.out_dir / kConfigFile).string(), checkpoint_path.string(), line + 1, a, b));
}

CsvFile::CsvFile(const fs::path& path,
                 const std::string& header,
                 std::optional<std::uintmax_t> resume_at)
    : path_(path) {
  if (resume_at) {
    std::error_code ec;
    const std::uintmax_t size = fs::file_size(path, ec);
    if (ec || size < *resume_at)
      throw InvalidArgument(fmt::format(
          "--resume: {} is shorter than the checkpoint recorded ({} bytes): the run directory "
          "was changed by hand",
          path.string(), *resume_at));
    fs::resize_file(path, *resume_at);  // drop the rows written after the checkpoint
    bytes_ = *resume_at;
    file_ = std::fopen(path.c_str(), "ab");
  } else {
    file_ = std::fopen(path.c_str(), "wb");
  }
  if (!file_) throw InvalidArgument(fmt::format("--out: cannot write {}", path.string()));
  if (!resume_at) Write(header);
}

CsvFile::~CsvFile() {
  if (file_) std::fclose(file_);
}

void CsvFile::Write(const std::string& row) {
  const std::string line = row + "\n";
  if (std::fwrite(line.data(), 1, line.size(), file_) != line.size() || std::fflush(file_) != 0)
    throw std::runtime_error(fmt::format("cannot write {}", path_.string()));
  bytes_ += line.size();
}

}  // namespace mnemo::agents::run_files
