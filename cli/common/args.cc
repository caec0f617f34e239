#include "cli/common/args.h"

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <charconv>
#include <iostream>
#include <limits>
#include <vector>

#include "core/errors.h"

namespace mnemo::cli {
namespace {

// Levenshtein distance, for "did you mean".
std::size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1] ? 1u : 0u)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

}  // namespace

void Fail(const std::string& message, int exit_code) {
  std::cerr << message << "\n";
  throw CLI::RuntimeError(message, exit_code);
}

std::uint64_t ParseSeed(const std::string& option, const std::string& text) {
  const std::string problem = fmt::format("must be an integer in [0, {}] (got '{}')",
                                          std::numeric_limits<std::uint64_t>::max(), text);
  const bool digits_only = !text.empty() && std::all_of(text.begin(), text.end(), [](char c) {
    return c >= '0' && c <= '9';
  });
  if (!digits_only) ThrowInvalid(option, problem);
  std::uint64_t value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size()) ThrowInvalid(option, problem);
  return value;
}

CLI::Option* AddSeedOption(CLI::App& app, std::uint64_t* seed, const std::string& description) {
  return app
      .add_option_function<std::string>(
          "--seed",
          [seed](const std::string& text) {
            try {
              *seed = ParseSeed("--seed", text);
            } catch (const mnemo::InvalidArgument& e) {
              throw CLI::ValidationError(e.what());
            }
          },
          description)
      ->type_name("UINT64")
      ->default_str(std::to_string(*seed));
}

CLI::Validator NonEmptyPath() {
  return CLI::Validator(
      [](const std::string& path) {
        return path.empty() ? std::string("empty path; use '-' for standard input/output")
                            : std::string();
      },
      "FILE");
}

std::string CheckSubcommands(const CLI::App& app, int argc, const char* const* argv) {
  const CLI::App* level = &app;
  std::string path = app.get_name();
  for (int i = 1; i <= argc; ++i) {
    if (level->get_require_subcommand_min() == 0) return "";
    std::vector<std::string> names;
    for (const CLI::App* sub : level->get_subcommands([](const CLI::App*) { return true; }))
      names.push_back(sub->get_name());
    std::sort(names.begin(), names.end());
    const std::string valid = fmt::format("valid subcommands: {}", fmt::join(names, ", "));
    if (i == argc) return fmt::format("{}: a subcommand is required; {}", path, valid);
    const std::string word = argv[i];
    if (!word.empty() && word[0] == '-') {
      // --help and --version are fine; anything else here is unknown (CLI11 would only say that
      // a subcommand is required).
      const std::string name = word.substr(0, word.find('='));
      if (level->get_option_no_throw(name) != nullptr) return "";
      return fmt::format("{}: unknown option '{}'; {}", path, name, valid);
    }
    const auto found = std::find(names.begin(), names.end(), word);
    if (found == names.end()) {
      std::string hint;
      std::size_t best = 3;
      for (const std::string& name : names)
        if (const std::size_t d = EditDistance(word, name); d < best) {
          best = d;
          hint = fmt::format(" (did you mean '{}'?)", name);
        }
      return fmt::format("{}: unknown subcommand '{}'; {}{}", path, word, valid, hint);
    }
    level = level->get_subcommand(word);
    path += " " + word;
  }
  return "";
}

}  // namespace mnemo::cli
