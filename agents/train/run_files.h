// The plumbing both training loops share (trainer.cc for DDPG/TD3, on_policy_trainer.cc for PPO):
// the run directory's file names, the Rng stream derivation, exact number formats for CSV rows
// and checkpoint state, and the appending CSV file whose length a checkpoint records.
#pragma once

#include <cstdint>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "agents/train/checkpoint.h"
#include "agents/train/config.h"
#include "agents/train/trainer.h"

namespace mnemo::agents::run_files {

inline constexpr const char* kConfigFile = "config.yaml";
inline constexpr const char* kProgressFile = "progress.csv";
inline constexpr const char* kEpisodesFile = "episodes.csv";
inline constexpr const char* kEvalFile = "eval.csv";
inline constexpr const char* kWriteProbe = ".mnemo-write-probe";
inline constexpr int kRecentEpisodes = 10;  // "recent return": the mean of the last 10 episodes

// No entry but, possibly, the write probe of CheckOutputDirectory and the temporary file of an
// interrupted atomic config.yaml write (WriteFileAtomically's "config.yaml.tmp-<pid>"): a run
// killed before its config.yaml existed never started.
bool EmptyApartFromProbe(const std::filesystem::path& dir);

// SplitMix64's finaliser: decorrelates the streams of nearby seeds (seed s, stream k+1 and seed
// s+1, stream k would otherwise start identical engines).
std::uint64_t StreamSeed(std::uint64_t seed, std::uint64_t stream);

// Doubles in the loop state are written as hex floats: exact, so a resumed run's sums continue
// bit for bit. FromHex / FromInt / FromUint throw InvalidArgument("checkpoint <key>: …").
std::string Hex(double x);
double FromHex(const std::string& text, const std::string& key);
std::int64_t FromInt(const std::string& text, const std::string& key);
std::uint64_t FromUint(const std::string& text, const std::string& key);

// A CSV number: empty for NaN (no value), else the shortest text that reads back exactly.
std::string Num(double x);
std::string Join(const std::vector<std::string>& fields);
// The mean of the recent returns (NaN when there are none).
double RecentReturn(const std::deque<double>& recent);
// "1h02m", "3m05s", "7s"; "?" for a negative or non-finite time.
std::string FormatDuration(double seconds);

// Where a run starts: with run.resume the newest valid checkpoint (each invalid one is reported on
// run.progress and skipped; nullopt if none), with run.force the old checkpoints are deleted, else
// nothing.
std::optional<CheckpointDirectory::Loaded> StartingCheckpoint(
    const TrainRunOptions& run, const CheckpointDirectory& checkpoints);

// A checkpoint continues the run it was written by: a configuration resolved since to other text
// (a config.yaml edited by hand, whose keys the agent's own records would silently override, such
// as a learning rate) is refused, naming the first line that differs.
void RequireSameConfig(const Checkpoint& checkpoint,
                       const TrainConfig& config,
                       const TrainRunOptions& run,
                       const std::filesystem::path& checkpoint_path);

// An appending CSV file whose length is known at every moment (for the checkpoint). With
// `resume_at` it is truncated to that length (the rows a killed run wrote after its last
// checkpoint go) and appended to; without, created with `header`. Every row is flushed.
class CsvFile {
 public:
  CsvFile(const std::filesystem::path& path,
          const std::string& header,
          std::optional<std::uintmax_t> resume_at);
  ~CsvFile();
  CsvFile(const CsvFile&) = delete;
  CsvFile& operator=(const CsvFile&) = delete;

  void Write(const std::string& row);
  std::uintmax_t bytes() const { return bytes_; }

 private:
  std::filesystem::path path_;
  std::FILE* file_ = nullptr;
  std::uintmax_t bytes_ = 0;
};

}  // namespace mnemo::agents::run_files
