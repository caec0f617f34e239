// The `mnemo train` and `mnemo eval` subcommands (agents/train/trainer.h does the work).
//   mnemo train --algo ddpg|td3|ppo|mappo [--mnemo] --env ID [--steps N] [--seed S]
//               [--config FILE.yaml]...
//               [--set key=value]... [--preset NAME|none] --out DIR [--force] [--quiet]
//       trains into DIR: config.yaml (the resolved config, version, git revision, machine),
//       progress.csv, episodes.csv, eval.csv, checkpoints/. The per-task preset of
//       agents/train/presets/<algo>.yaml is applied unless --preset none.
//   mnemo train --resume DIR
//       continues the run in DIR from its newest valid checkpoint (with DIR/config.yaml).
//   mnemo eval DIR [--episodes N] [--seed S] [--checkpoint FILE]
//       loads the newest (or the given) checkpoint and prints each episode's return, then
//       `mean return X ± Y over N episodes` (Y: the population standard deviation).
// Exit status 0 on success, 2 on a bad argument or configuration (refused before training
// starts), 1 when the run fails (divergence: the last good checkpoint is kept).
#pragma once

namespace CLI {
class App;
}  // namespace CLI

namespace mnemo::traincli {

void AddTrainCommand(CLI::App& app);
void AddEvalCommand(CLI::App& app);

}  // namespace mnemo::traincli
