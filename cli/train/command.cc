#include "cli/train/command.h"

#include <fmt/format.h>
#include <sys/utsname.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "agents/nn/gemm.h"
#include "agents/train/config.h"
#include "agents/train/trainer.h"
#include "cli/common/args.h"
#include "cli/oracle/oracle.h"
#include "core/errors.h"

#ifndef MNEMO_GIT_REVISION
#define MNEMO_GIT_REVISION "unknown"
#endif

namespace mnemo::traincli {
namespace {

namespace fs = std::filesystem;
using cli::Fail;

std::string CpuModel() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) return line.substr(line.find_first_not_of(' ', colon + 1));
    }
  return "unknown";
}

// What config.yaml records under `run:` about the program and the machine.
std::vector<std::pair<std::string, std::string>> RunInfo() {
  utsname u{};
  std::string system = "unknown";
  if (uname(&u) == 0) system = fmt::format("{} {} {}", u.sysname, u.release, u.machine);
  return {{"mnemo_version", std::string(oracle::MnemoVersion())},
          {"git_revision", MNEMO_GIT_REVISION},
          {"system", system},
          {"cpu", CpuModel()},
          {"gemm_path", std::string(nn::GemmPathName(nn::ActiveGemmPath()))}};
}

struct TrainArgs {
  std::string algo, env, preset, out, resume;
  std::optional<std::int64_t> steps;
  std::string seed_text;
  bool mnemo = false, force = false, quiet = false;
  std::vector<std::string> configs, sets;
};

int RunTrain(const TrainArgs& a, CLI::App& cmd) {
  agents::TrainRunOptions run;
  run.progress = a.quiet ? nullptr : &std::cerr;
  // For the resume tests: die by SIGKILL right after the first reported step >= N (a real kill,
  // not a clean stop; the on-policy loop reports every vector step, num_envs env steps apart).
  if (const char* at = std::getenv("MNEMO_TRAIN_SIGKILL_AT_STEP"); at != nullptr && *at != '\0') {
    const std::int64_t kill_step = std::atoll(at);
    run.after_step = [kill_step](std::int64_t step) {
      if (step >= kill_step) std::raise(SIGKILL);
      return true;
    };
  }
  run.run_info = RunInfo();
  agents::TrainConfig config;
  try {
    if (!a.resume.empty()) {
      // Everything comes from the run directory; a flag that would change the run is refused.
      for (const char* name : {"--algo", "--env", "--steps", "--seed", "--config", "--set",
                               "--preset", "--mnemo", "--out", "--force"})
        if (cmd.count(name) > 0)
          Fail(fmt::format("{}: not allowed with --resume (the run's config.yaml decides)", name),
               cli::kExitUsage);
      run.out_dir = a.resume;
      run.resume = true;
      const fs::path config_path = run.out_dir / "config.yaml";
      if (!fs::exists(config_path))
        Fail(fmt::format("--resume: {} is missing: not a run directory (a run killed before it "
                         "wrote its config.yaml never started: run its command again)",
                         config_path.string()),
             cli::kExitUsage);
      agents::LoadYamlFileInto(config, config_path);
      config.Validate();
    } else {
      if (a.out.empty()) Fail("--out: required (the run directory)", cli::kExitUsage);
      agents::TrainConfigRequest request;
      if (!a.algo.empty()) request.algo = agents::ParseAlgo(a.algo, "--algo");
      if (!a.env.empty()) request.env_id = a.env;
      if (cmd.count("--mnemo") > 0) request.use_mnemo = a.mnemo;
      request.total_steps = a.steps;
      if (!a.seed_text.empty()) request.seed = cli::ParseSeed("--seed", a.seed_text);
      for (const std::string& f : a.configs) request.config_files.emplace_back(f);
      request.sets = a.sets;
      request.preset = a.preset;
      config = agents::ResolveTrainConfig(request);
      run.out_dir = a.out;
      run.force = a.force;
    }
    agents::CheckOutputDirectory(run);
  } catch (const InvalidArgument& e) {
    Fail(fmt::format("mnemo train: {}", e.what()), cli::kExitUsage);
  }

  if (!a.quiet)
    std::cerr << fmt::format("mnemo train: {} on {}{}, {} steps, seed {} -> {}\n",
                             agents::ToString(config.algo), config.env_id,
                             !config.use_mnemo    ? ""
                             : config.on_policy() ? " + Mnemo-pi"
                                                  : " + Mnemo-G",
                             config.total_steps, config.seed, run.out_dir.string());
  agents::TrainSummary s;
  try {
    s = agents::RunTraining(config, run);
  } catch (const InvalidArgument& e) {
    Fail(fmt::format("mnemo train: {}", e.what()), cli::kExitUsage);
  } catch (const std::exception& e) {
    Fail(fmt::format("mnemo train: {}", e.what()), cli::kExitFailure);
  }
  if (s.diverged) Fail(fmt::format("mnemo train: {}", s.message), cli::kExitFailure);
  if (!a.quiet) {
    std::cerr << fmt::format("mnemo train: done, {} steps, {} episodes in {:.1f} s", s.steps,
                             s.episodes, s.seconds);
    if (s.final_eval_mean)
      std::cerr << fmt::format("; evaluation {:.2f} ± {:.2f}", *s.final_eval_mean,
                               *s.final_eval_std);
    std::cerr << "\n";
  }
  return 0;
}

}  // namespace

void AddTrainCommand(CLI::App& app) {
  auto args = std::make_shared<TrainArgs>();
  CLI::App* cmd = app.add_subcommand(
      "train",
      "Train DDPG, TD3, PPO or MAPPO, with or without Mnemo (G or pi), on a registered task");
  cmd->add_option("--algo", args->algo,
                  "ddpg | td3 | ppo | mappo (default td3; mappo: the multi-agent mpe/ tasks)");
  cmd->add_flag("--mnemo", args->mnemo,
                "Mnemo-G in the actor update (DDPG/TD3, mnemo.* keys) or Mnemo-pi in the PPO / "
                "MAPPO update (mnemo_pi.* keys)");
  cmd->add_option("--env", args->env, "task id (mnemo env list)");
  cmd->add_option("--steps", args->steps, "environment steps (train.total_steps)");
  cmd->add_option("--seed", args->seed_text, "run seed (train.seed)");
  cmd->add_option("--config", args->configs, "YAML file of keys (repeatable, in order)");
  cmd->add_option("--set", args->sets, "key=value (repeatable, after --config)");
  cmd->add_option("--preset", args->preset,
                  "entry of presets/<algo>.yaml (default: the env id's entry; none: no preset)");
  cmd->add_option("--out", args->out, "run directory (must be empty unless --force)");
  cmd->add_flag("--force", args->force, "replace the run in a non-empty --out");
  cmd->add_option("--resume", args->resume, "continue the run in this directory");
  cmd->add_flag("--quiet", args->quiet, "no progress lines on stderr");
  cmd->callback([args, cmd]() {
    const int code = RunTrain(*args, *cmd);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

void AddEvalCommand(CLI::App& app) {
  struct EvalArgs {
    std::string dir, checkpoint, seed_text;
    int episodes = 10;
  };
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand(
      "eval", "Evaluate a trained run's deterministic policy (newest checkpoint by default)");
  cmd->add_option("DIR", args->dir, "run directory (mnemo train --out)")->required();
  cmd->add_option("--episodes", args->episodes, "episodes (default 10)");
  cmd->add_option("--seed", args->seed_text,
                  "first episode's seed (default: the run's train.eval_seed)");
  cmd->add_option("--checkpoint", args->checkpoint, "a checkpoint file instead of the newest");
  cmd->callback([args]() {
    agents::LoadedRunEvaluation e;
    try {
      std::optional<std::uint64_t> seed;
      if (!args->seed_text.empty()) seed = cli::ParseSeed("--seed", args->seed_text);
      e = agents::EvaluateRun(args->dir, args->episodes, seed, args->checkpoint);
    } catch (const InvalidArgument& ex) {
      Fail(fmt::format("mnemo eval: {}", ex.what()), cli::kExitUsage);
    } catch (const std::exception& ex) {
      Fail(fmt::format("mnemo eval: {}", ex.what()), cli::kExitFailure);
    }
    std::cout << fmt::format("checkpoint {} (step {})\n", e.checkpoint.string(), e.step);
    for (std::size_t i = 0; i < e.result.returns.size(); ++i)
      std::cout << fmt::format("episode {}: return {} length {}\n", i, e.result.returns[i],
                               e.result.lengths[i]);
    std::cout << fmt::format("mean return {:.2f} ± {:.2f} over {} episodes\n", e.result.mean(),
                             e.result.std(), e.result.returns.size());
  });
}

}  // namespace mnemo::traincli
