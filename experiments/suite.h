// A suite: the cells of an experiment (algorithm × task × seed × with/without Mnemo), read from a
// YAML file (experiments/suites/*.yaml). Each cell is one `mnemo train` run; the baseline and its
// + Mnemo twin share every key but train.mnemo (issue 14: "identical hyperparameters otherwise").
//
// The file, every key but `name` and `entries` optional:
//
//   name: smoke                          # [A-Za-z0-9_.-]+, names the suite in reports
//   seeds: [123, 321, 666]               # default: the paper's three seeds
//   protocol:                            # the evaluation protocol, as train.* keys of every cell
//     eval_every: 1000                   #   train.eval_every   (default: the trainer's, 5000)
//     eval_episodes: 10                  #   train.eval_episodes (default: the trainer's, 10)
//     checkpoint_every: 1000             #   train.checkpoint_every (default: the trainer's)
//   resources: {cpus: 1, mem: 2G, time: "01:00:00"}   # per cell, for `plan --emit slurm`
//   entries:
//     - algo: td3                        # ddpg | td3 | ppo (mappo once `mnemo train` has it)
//       envs: [Pendulum-v1, Hopper-v4]   # registered ids (`mnemo env list`)
//       steps: 20000                     # train.total_steps of each cell
//       set: {td3.learning_starts: 1000} # extra train keys, the same for baseline and Mnemo
//       mnemo: [false, true]             # default both: the pairs
//       resources: {time: "00:20:00"}    # overrides the suite's, field by field
//       protocol: {eval_every: 20000}    # likewise (e.g. PPO's budgets are 10x the others')
//   paper:                               # the paper's own numbers, shown beside ours, labelled
//     source: "Mnemo paper, Table 1"
//     results:
//       - {algo: td3, env: Hopper-v4, label: "MuJoCo - Hopper", mnemo: false,
//          mean: 3007.61, std: 682.26, budget: "not stated"}
//
// Errors are InvalidArgument naming the file, the field and the value ("smoke.yaml:
// entries[1].algo: unknown algorithm (got sac); one of ddpg, td3, ppo, mappo"). Env ids are checked
// against the binary's `mnemo env list` by the runner (experiments/ does not link envs/); an
// algorithm that cannot run on a task (DDPG on a Discrete task) is refused by the cell's own `mnemo
// train`, whose message the runner reports.
#pragma once

#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace mnemo::experiments {

// What one cell asks a cluster for (Slurm's --cpus-per-task, --mem, --time).
struct Resources {
  int cpus = 1;                   // >= 1
  std::string mem = "2G";         // Slurm's size syntax: digits and an optional K|M|G|T
  std::string time = "01:00:00";  // Slurm's time syntax: [D-]HH:MM:SS or MM:SS or minutes
};

// The evaluation protocol (and checkpoint spacing) as train.* keys; unset = the trainer's default
// or the task preset's.
struct Protocol {
  std::optional<std::int64_t> eval_every;        // train.eval_every, >= 0
  std::optional<std::int64_t> eval_episodes;     // train.eval_episodes, >= 1
  std::optional<std::int64_t> checkpoint_every;  // train.checkpoint_every, >= 0
};

struct SuiteEntry {
  std::string algo;               // ddpg | td3 | ppo | mappo
  std::vector<std::string> envs;  // non-empty, no duplicates
  std::int64_t steps = 0;         // train.total_steps, >= 1
  // Extra train keys in file order ("td3.learning_starts", "1000"); train.algo, train.env_id,
  // train.total_steps, train.seed and train.mnemo are the cell's own and refused here.
  std::vector<std::pair<std::string, std::string>> set;
  std::vector<bool> mnemo = {false, true};  // which of baseline / + Mnemo to run
  Resources resources;
  Protocol protocol;  // the suite's, overridden field by field by the entry's
};

struct PaperResult {
  std::string algo, env, label;  // label: the paper's own name of the task ("MuJoCo - Hopper")
  bool mnemo = false;
  double mean = 0.0, std = 0.0;
  std::string budget;  // as the paper states it ("2M steps", "not stated")
};

struct PaperNumbers {
  std::string source;
  std::vector<PaperResult> results;
};

struct Suite {
  std::string name;
  std::vector<std::uint64_t> seeds = {123, 321, 666};  // the paper's three seeds
  Protocol protocol;
  std::vector<SuiteEntry> entries;
  std::optional<PaperNumbers> paper;
};

// One `mnemo train` run of the suite.
struct Cell {
  std::string id;    // "<algo>[+mnemo]__<env id with '/' -> '_'>__s<seed>"
  std::string algo;  // as in the entry
  std::string env;
  bool mnemo = false;
  std::uint64_t seed = 0;
  std::int64_t steps = 0;
  std::string pair;  // "<algo>|<env>": the baseline and its + Mnemo twin share it
  std::string dir;   // "cells/<id>", relative to the suite's output directory
  // The train keys of the protocol and the entry's `set`, in that order.
  std::vector<std::pair<std::string, std::string>> set;
  Resources resources;
};

// Every env id of the suite must be in `known` (the ids `mnemo env list` prints): InvalidArgument
// "<origin>: entries[i].envs[k]: unknown env id (got X; <known_from> lists ...)".
void CheckEnvIds(const Suite& suite,
                 const std::set<std::string>& known,
                 const std::string& origin,
                 const std::string& known_from);

// The algorithms a suite may name.
const std::vector<std::string>& KnownAlgorithms();

// Parses a suite from YAML text; `origin` names it in messages (the file name).
Suite ParseSuite(const std::string& yaml_text, const std::string& origin);
// Reads and parses a file; InvalidArgument "<path>: cannot read" when it cannot be read.
Suite LoadSuiteFile(const std::string& path, std::string* text = nullptr);

std::string CellId(const std::string& algo, bool mnemo, const std::string& env, std::uint64_t seed);

// Every cell, entry by entry, env by env, seed by seed, baseline before + Mnemo. Ids are unique
// (an entry repeating another's algo/env/seed/mnemo is refused by ParseSuite).
std::vector<Cell> SuiteCells(const Suite& suite);

// The arguments after the program name of a fresh `mnemo train` run of `cell` into `run_dir`
// (--force: the directory already holds the runner's train.log and cell.json).
std::vector<std::string> TrainArguments(const Cell& cell, const std::string& run_dir);

// One line per fact that decides a cell's result or the suite's identity ("name: smoke",
// "cell td3__Pendulum-v1__s123: train --algo td3 ..."), for telling two suites apart.
std::vector<std::string> CanonicalLines(const Suite& suite);
// The first difference between two suites' canonical lines, "" if none: "cell X: ... in A but
// ... in B", "cell X: only in B".
std::string DescribeDifference(const Suite& a,
                               const std::string& a_name,
                               const Suite& b,
                               const std::string& b_name);

// manifest.json (the contract with `mnemo experiment report`): {"suite", "seeds", "cells": [{"id",
// "algo", "env", "mnemo", "seed", "steps", "pair", "dir", "set"}...], and with a paper block
// "paper_source" and "paper": [{"algo", "env", "label", "mnemo", "mean", "std", "budget"}...]}.
std::string ManifestJson(const Suite& suite);

// A JSON string literal (quotes included) for `text`.
std::string JsonString(const std::string& text);

}  // namespace mnemo::experiments
