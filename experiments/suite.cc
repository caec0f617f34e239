#include "experiments/suite.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "core/errors.h"

namespace mnemo::experiments {
namespace {

// "<origin>:<line>: <field>: <problem>" (1-based line of the node, when yaml-cpp knows it).
[[noreturn]] void Fail(const std::string& origin,
                       const YAML::Node& node,
                       const std::string& field,
                       const std::string& problem) {
  std::string where = origin;
  if (node.IsDefined() && node.Mark().line >= 0) where += fmt::format(":{}", node.Mark().line + 1);
  throw InvalidArgument(fmt::format("{}: {}: {}", where, field, problem));
}

std::string Shown(const YAML::Node& node) {
  if (node.IsScalar()) return node.Scalar();
  YAML::Emitter out;
  out << YAML::Flow << node;
  return out.c_str();
}

void RequireKeys(const std::string& origin,
                 const YAML::Node& map,
                 const std::string& field,
                 const std::vector<std::string>& allowed) {
  if (!map.IsMap()) Fail(origin, map, field, fmt::format("must be a mapping (got {})", Shown(map)));
  for (const auto& kv : map) {
    const std::string key = kv.first.as<std::string>();
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      std::string list;
      for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
      Fail(origin, kv.first, field.empty() ? key : field + "." + key,
           fmt::format("unknown key; the keys here are {}", list));
    }
  }
}

std::string ScalarText(const std::string& origin,
                       const YAML::Node& node,
                       const std::string& field) {
  if (!node.IsScalar() || node.Scalar().empty())
    Fail(origin, node, field, fmt::format("must be a non-empty scalar (got {})", Shown(node)));
  return node.Scalar();
}

// A whole number in [lo, hi] (the text, so "1e3" or "2.5" are refused rather than truncated).
std::int64_t Integer(const std::string& origin,
                     const YAML::Node& node,
                     const std::string& field,
                     std::int64_t lo,
                     std::int64_t hi) {
  const std::string text = ScalarText(origin, node, field);
  std::size_t used = 0;
  long long value = 0;
  bool ok = !text.empty() && (std::isdigit(static_cast<unsigned char>(text[0])) || text[0] == '-');
  if (ok) {
    try {
      value = std::stoll(text, &used);
    } catch (const std::exception&) {
      ok = false;
    }
  }
  if (!ok || used != text.size())
    Fail(origin, node, field, fmt::format("must be a whole number (got {})", text));
  if (value < lo || value > hi)
    Fail(origin, node, field, fmt::format("must be in [{}, {}] (got {})", lo, hi, text));
  return value;
}

std::uint64_t Seed(const std::string& origin, const YAML::Node& node, const std::string& field) {
  const std::string text = ScalarText(origin, node, field);
  if (text.find_first_not_of("0123456789") != std::string::npos || text.size() > 20)
    Fail(origin, node, field, fmt::format("must be an integer >= 0 (got {})", text));
  try {
    std::size_t used = 0;
    const unsigned long long v = std::stoull(text, &used);
    return v;
  } catch (const std::exception&) {
    Fail(origin, node, field, fmt::format("must be an integer below 2^64 (got {})", text));
  }
}

double Number(const std::string& origin, const YAML::Node& node, const std::string& field) {
  const std::string text = ScalarText(origin, node, field);
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(v))
    Fail(origin, node, field, fmt::format("must be a finite number (got {})", text));
  return v;
}

bool Bool(const std::string& origin, const YAML::Node& node, const std::string& field) {
  const std::string text = ScalarText(origin, node, field);
  if (text == "true") return true;
  if (text == "false") return false;
  Fail(origin, node, field, fmt::format("must be true or false (got {})", text));
}

YAML::Node Sequence(const std::string& origin, const YAML::Node& node, const std::string& field) {
  if (!node.IsSequence() || node.size() == 0)
    Fail(origin, node, field, fmt::format("must be a non-empty list (got {})", Shown(node)));
  return node;
}

// Slurm's --mem: digits with an optional unit suffix.
void CheckMem(const std::string& origin, const YAML::Node& node, const std::string& field) {
  static const std::regex mem(R"(^[0-9]+[KMGT]?$)");
  const std::string text = ScalarText(origin, node, field);
  if (!std::regex_match(text, mem))
    Fail(origin, node, field,
         fmt::format("must be a Slurm size such as 2G or 4096M (got {})", text));
}

// Slurm's --time: "minutes", "MM:SS", "HH:MM:SS", "D-HH", "D-HH:MM", "D-HH:MM:SS".
void CheckTime(const std::string& origin, const YAML::Node& node, const std::string& field) {
  static const std::regex time(
      R"(^([0-9]+|[0-9]+:[0-9]{2}|[0-9]+:[0-9]{2}:[0-9]{2}|[0-9]+-[0-9]+(:[0-9]{2}){0,2})$)");
  const std::string text = ScalarText(origin, node, field);
  if (!std::regex_match(text, time))
    Fail(origin, node, field,
         fmt::format("must be a Slurm time such as 01:30:00 or 2-00:00:00 (got {})", text));
}

Protocol ParseProtocol(const std::string& origin,
                       const YAML::Node& p,
                       const std::string& field,
                       Protocol base) {
  RequireKeys(origin, p, field, {"eval_every", "eval_episodes", "checkpoint_every"});
  constexpr std::int64_t kMax = 999'999'999'999;
  if (p["eval_every"])
    base.eval_every = Integer(origin, p["eval_every"], field + ".eval_every", 0, kMax);
  if (p["eval_episodes"])
    base.eval_episodes = Integer(origin, p["eval_episodes"], field + ".eval_episodes", 1, 100000);
  if (p["checkpoint_every"])
    base.checkpoint_every =
        Integer(origin, p["checkpoint_every"], field + ".checkpoint_every", 0, kMax);
  return base;
}

Resources ParseResources(const std::string& origin,
                         const YAML::Node& node,
                         const std::string& field,
                         Resources base) {
  RequireKeys(origin, node, field, {"cpus", "mem", "time"});
  if (node["cpus"])
    base.cpus = static_cast<int>(Integer(origin, node["cpus"], field + ".cpus", 1, 1024));
  if (node["mem"]) {
    CheckMem(origin, node["mem"], field + ".mem");
    base.mem = node["mem"].Scalar();
  }
  if (node["time"]) {
    CheckTime(origin, node["time"], field + ".time");
    base.time = node["time"].Scalar();
  }
  return base;
}

// Keys that the suite sets per cell itself: refused in an entry's `set`.
bool IsCellKey(const std::string& key) {
  return key == "train.algo" || key == "train.env_id" || key == "train.total_steps" ||
         key == "train.seed" || key == "train.mnemo";
}

}  // namespace

void CheckEnvIds(const Suite& suite,
                 const std::set<std::string>& known,
                 const std::string& origin,
                 const std::string& known_from) {
  for (std::size_t i = 0; i < suite.entries.size(); ++i)
    for (std::size_t k = 0; k < suite.entries[i].envs.size(); ++k) {
      const std::string& env = suite.entries[i].envs[k];
      if (known.count(env)) continue;
      // A near miss: the known id equal to it but for case or the version suffix.
      std::string hint;
      const auto stem = [](std::string s) {
        const auto v = s.rfind("-v");
        if (v != std::string::npos) s = s.substr(0, v);
        std::transform(s.begin(), s.end(), s.begin(),
                       [](unsigned char c) { return std::tolower(c); });
        return s;
      };
      for (const std::string& id : known)
        if (stem(id) == stem(env)) hint += (hint.empty() ? "; did you mean " : " or ") + id;
      throw InvalidArgument(
          fmt::format("{}: entries[{}].envs[{}]: unknown env id (got {}{}; {} lists the ids)",
                      origin, i, k, env, hint.empty() ? "" : hint + "?", known_from));
    }
}

const std::vector<std::string>& KnownAlgorithms() {
  static const std::vector<std::string> algos = {"ddpg", "td3", "ppo", "mappo"};
  return algos;
}

Suite ParseSuite(const std::string& yaml_text, const std::string& origin) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw InvalidArgument(
        fmt::format("{}:{}: not valid YAML ({})", origin, e.mark.line + 1, e.msg));
  }
  if (!root.IsMap())
    throw InvalidArgument(origin + ": a suite is a YAML mapping (name, entries, ...)");
  RequireKeys(origin, root, "", {"name", "seeds", "protocol", "resources", "entries", "paper"});

  Suite suite;
  if (!root["name"]) throw InvalidArgument(origin + ": name: required (the suite's name)");
  suite.name = ScalarText(origin, root["name"], "name");
  static const std::regex name_re(R"(^[A-Za-z0-9_.-]+$)");
  if (!std::regex_match(suite.name, name_re))
    Fail(origin, root["name"], "name",
         fmt::format("letters, digits, '_', '.' and '-' only (got {})", suite.name));

  if (root["seeds"]) {
    suite.seeds.clear();
    const YAML::Node seeds = Sequence(origin, root["seeds"], "seeds");
    for (std::size_t i = 0; i < seeds.size(); ++i) {
      const std::string field = fmt::format("seeds[{}]", i);
      const std::uint64_t s = Seed(origin, seeds[i], field);
      if (std::find(suite.seeds.begin(), suite.seeds.end(), s) != suite.seeds.end())
        Fail(origin, seeds[i], field, fmt::format("duplicate seed (got {})", s));
      suite.seeds.push_back(s);
    }
  }

  if (root["protocol"]) suite.protocol = ParseProtocol(origin, root["protocol"], "protocol", {});
  Resources defaults;
  if (root["resources"])
    defaults = ParseResources(origin, root["resources"], "resources", defaults);

  if (!root["entries"]) throw InvalidArgument(origin + ": entries: required (the list of runs)");
  const YAML::Node entries = Sequence(origin, root["entries"], "entries");
  std::set<std::string> ids;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const YAML::Node e = entries[i];
    const std::string f = fmt::format("entries[{}]", i);
    RequireKeys(origin, e, f, {"algo", "envs", "steps", "set", "mnemo", "resources", "protocol"});
    SuiteEntry entry;
    if (!e["algo"]) Fail(origin, e, f + ".algo", "required (ddpg, td3, ppo or mappo)");
    entry.algo = ScalarText(origin, e["algo"], f + ".algo");
    const auto& known = KnownAlgorithms();
    if (std::find(known.begin(), known.end(), entry.algo) == known.end())
      Fail(origin, e["algo"], f + ".algo",
           fmt::format("unknown algorithm (got {}); one of ddpg, td3, ppo, mappo", entry.algo));
    if (!e["envs"]) Fail(origin, e, f + ".envs", "required (a list of env ids)");
    const YAML::Node envs = Sequence(origin, e["envs"], f + ".envs");
    static const std::regex env_re(R"(^[A-Za-z0-9_./-]+$)");
    for (std::size_t k = 0; k < envs.size(); ++k) {
      const std::string ef = fmt::format("{}.envs[{}]", f, k);
      const std::string env = ScalarText(origin, envs[k], ef);
      if (!std::regex_match(env, env_re))
        Fail(origin, envs[k], ef,
             fmt::format("not an env id: letters, digits, '_', '.', '/' and '-' (got {})", env));
      if (std::find(entry.envs.begin(), entry.envs.end(), env) != entry.envs.end())
        Fail(origin, envs[k], ef, fmt::format("duplicate env id (got {})", env));
      entry.envs.push_back(env);
    }
    if (!e["steps"]) Fail(origin, e, f + ".steps", "required (train.total_steps of each cell)");
    entry.steps = Integer(origin, e["steps"], f + ".steps", 1, 999'999'999'999);
    if (e["set"]) {
      const YAML::Node set = e["set"];
      if (!set.IsMap())
        Fail(origin, set, f + ".set",
             fmt::format("must be a mapping key: value (got {})", Shown(set)));
      for (const auto& kv : set) {
        const std::string key = kv.first.as<std::string>();
        const std::string kf = f + ".set." + key;
        if (IsCellKey(key))
          Fail(origin, kv.first, kf,
               "set by the suite itself (algo, envs, steps, seeds, mnemo); not allowed in set");
        if (key == "train.eval_every" || key == "train.eval_episodes" ||
            key == "train.checkpoint_every")
          Fail(origin, kv.first, kf, "part of the protocol: use protocol.* (suite or entry)");
        entry.set.emplace_back(key, ScalarText(origin, kv.second, kf));
      }
    }
    if (e["mnemo"]) {
      entry.mnemo.clear();
      const YAML::Node m = Sequence(origin, e["mnemo"], f + ".mnemo");
      for (std::size_t k = 0; k < m.size(); ++k) {
        const std::string mf = fmt::format("{}.mnemo[{}]", f, k);
        const bool b = Bool(origin, m[k], mf);
        if (std::find(entry.mnemo.begin(), entry.mnemo.end(), b) != entry.mnemo.end())
          Fail(origin, m[k], mf, fmt::format("duplicate (got {})", b ? "true" : "false"));
        entry.mnemo.push_back(b);
      }
      std::sort(entry.mnemo.begin(), entry.mnemo.end());  // baseline first
    }
    entry.protocol = suite.protocol;
    if (e["protocol"])
      entry.protocol = ParseProtocol(origin, e["protocol"], f + ".protocol", suite.protocol);
    entry.resources = defaults;
    if (e["resources"])
      entry.resources = ParseResources(origin, e["resources"], f + ".resources", defaults);
    for (const std::string& env : entry.envs)
      for (const std::uint64_t seed : suite.seeds)
        for (const bool m : entry.mnemo) {
          const std::string id = CellId(entry.algo, m, env, seed);
          if (!ids.insert(id).second)
            Fail(origin, e, f, fmt::format("cell {} is already in an earlier entry", id));
        }
    suite.entries.push_back(std::move(entry));
  }

  if (root["paper"]) {
    const YAML::Node p = root["paper"];
    RequireKeys(origin, p, "paper", {"source", "results"});
    PaperNumbers paper;
    if (p["source"]) paper.source = ScalarText(origin, p["source"], "paper.source");
    if (p["results"]) {
      const YAML::Node rs = Sequence(origin, p["results"], "paper.results");
      for (std::size_t i = 0; i < rs.size(); ++i) {
        const std::string f = fmt::format("paper.results[{}]", i);
        const YAML::Node r = rs[i];
        RequireKeys(origin, r, f, {"algo", "env", "label", "mnemo", "mean", "std", "budget"});
        PaperResult result;
        for (const char* k : {"algo", "env", "mean", "std"})
          if (!r[k]) Fail(origin, r, f + "." + k, "required");
        result.algo = ScalarText(origin, r["algo"], f + ".algo");
        result.env = ScalarText(origin, r["env"], f + ".env");
        result.label = r["label"] ? ScalarText(origin, r["label"], f + ".label") : result.env;
        result.mnemo = r["mnemo"] ? Bool(origin, r["mnemo"], f + ".mnemo") : false;
        result.mean = Number(origin, r["mean"], f + ".mean");
        result.std = Number(origin, r["std"], f + ".std");
        if (result.std < 0)
          Fail(origin, r["std"], f + ".std",
               fmt::format("must be >= 0 (got {})", r["std"].Scalar()));
        result.budget = r["budget"] ? ScalarText(origin, r["budget"], f + ".budget") : "";
        paper.results.push_back(std::move(result));
      }
    }
    suite.paper = std::move(paper);
  }
  return suite;
}

Suite LoadSuiteFile(const std::string& path, std::string* text) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InvalidArgument(fmt::format("{}: cannot read the suite file", path));
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (text != nullptr) *text = buffer.str();
  return ParseSuite(buffer.str(), path);
}

std::string CellId(const std::string& algo,
                   bool mnemo,
                   const std::string& env,
                   std::uint64_t seed) {
  std::string e = env;
  std::replace(e.begin(), e.end(), '/', '_');
  return fmt::format("{}{}__{}__s{}", algo, mnemo ? "+mnemo" : "", e, seed);
}

std::vector<Cell> SuiteCells(const Suite& suite) {
  std::vector<Cell> cells;
  for (const SuiteEntry& entry : suite.entries) {
    std::vector<std::pair<std::string, std::string>> protocol;
    const Protocol& p = entry.protocol;
    if (p.eval_every) protocol.emplace_back("train.eval_every", std::to_string(*p.eval_every));
    if (p.eval_episodes)
      protocol.emplace_back("train.eval_episodes", std::to_string(*p.eval_episodes));
    if (p.checkpoint_every)
      protocol.emplace_back("train.checkpoint_every", std::to_string(*p.checkpoint_every));
    for (const std::string& env : entry.envs)
      for (const std::uint64_t seed : suite.seeds)
        for (const bool m : entry.mnemo) {
          Cell c;
          c.id = CellId(entry.algo, m, env, seed);
          c.algo = entry.algo;
          c.env = env;
          c.mnemo = m;
          c.seed = seed;
          c.steps = entry.steps;
          c.pair = entry.algo + "|" + env;
          c.dir = "cells/" + c.id;
          c.set = protocol;
          c.set.insert(c.set.end(), entry.set.begin(), entry.set.end());
          c.resources = entry.resources;
          cells.push_back(std::move(c));
        }
  }
  return cells;
}

std::vector<std::string> TrainArguments(const Cell& cell, const std::string& run_dir) {
  std::vector<std::string> args = {"train",
                                   "--algo",
                                   cell.algo,
                                   "--env",
                                   cell.env,
                                   "--steps",
                                   std::to_string(cell.steps),
                                   "--seed",
                                   std::to_string(cell.seed)};
  if (cell.mnemo) args.push_back("--mnemo");
  for (const auto& [key, value] : cell.set) {
    args.push_back("--set");
    args.push_back(key + "=" + value);
  }
  args.insert(args.end(), {"--out", run_dir, "--force"});
  return args;
}

std::vector<std::string> CanonicalLines(const Suite& suite) {
  std::vector<std::string> lines = {"name: " + suite.name};
  for (const Cell& c : SuiteCells(suite)) {
    std::string args;
    for (const std::string& a : TrainArguments(c, c.dir)) args += (args.empty() ? "" : " ") + a;
    lines.push_back(fmt::format("cell {}: {}", c.id, args));
    lines.push_back(fmt::format("cell {} resources: cpus {} mem {} time {}", c.id, c.resources.cpus,
                                c.resources.mem, c.resources.time));
  }
  if (suite.paper) {
    lines.push_back("paper source: " + suite.paper->source);
    for (std::size_t i = 0; i < suite.paper->results.size(); ++i) {
      const PaperResult& r = suite.paper->results[i];
      lines.push_back(fmt::format("paper result {}: {} {} {} {} {} {} {}", i, r.algo, r.env,
                                  r.label, r.mnemo, FormatNumber(r.mean), FormatNumber(r.std),
                                  r.budget));
    }
  }
  return lines;
}

std::string DescribeDifference(const Suite& a,
                               const std::string& a_name,
                               const Suite& b,
                               const std::string& b_name) {
  // Lines keyed by what precedes ": " (the subject), so a changed value names its subject.
  auto keyed = [](const Suite& s) {
    std::vector<std::pair<std::string, std::string>> out;
    for (const std::string& line : CanonicalLines(s)) {
      const auto colon = line.find(": ");
      out.emplace_back(line.substr(0, colon), line.substr(colon + 2));
    }
    return out;
  };
  const auto ka = keyed(a), kb = keyed(b);
  std::map<std::string, std::string> mb(kb.begin(), kb.end());
  std::map<std::string, std::string> ma(ka.begin(), ka.end());
  for (const auto& [subject, value] : ka) {
    const auto it = mb.find(subject);
    if (it == mb.end()) return fmt::format("{}: in {} but not in {}", subject, a_name, b_name);
    if (it->second != value)
      return fmt::format("{}: `{}` in {} but `{}` in {}", subject, value, a_name, it->second,
                         b_name);
  }
  for (const auto& [subject, value] : kb)
    if (!ma.count(subject)) return fmt::format("{}: in {} but not in {}", subject, b_name, a_name);
  return "";
}

std::string JsonString(const std::string& text) {
  std::string out = "\"";
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    switch (ch) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (c < 0x20)
          out += fmt::format("\\u{:04x}", c);
        else
          out += ch;
    }
  }
  return out + "\"";
}

std::string ManifestJson(const Suite& suite) {
  std::string out = "{\n  \"suite\": " + JsonString(suite.name) + ",\n  \"seeds\": [";
  for (std::size_t i = 0; i < suite.seeds.size(); ++i)
    out += (i ? ", " : "") + std::to_string(suite.seeds[i]);
  out += "],\n  \"cells\": [";
  const std::vector<Cell> cells = SuiteCells(suite);
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const Cell& c = cells[i];
    std::string set;
    for (const auto& [k, v] : c.set)
      set += (set.empty() ? "" : ", ") + JsonString(k) + ": " + JsonString(v);
    out += fmt::format(
        "{}\n    {{\"id\": {}, \"algo\": {}, \"env\": {}, \"mnemo\": {}, \"seed\": {}, "
        "\"steps\": {}, \"pair\": {}, \"dir\": {}, \"set\": {{{}}}}}",
        i ? "," : "", JsonString(c.id), JsonString(c.algo), JsonString(c.env),
        c.mnemo ? "true" : "false", c.seed, c.steps, JsonString(c.pair), JsonString(c.dir), set);
  }
  out += "\n  ]";
  if (suite.paper) {
    // "paper": a list of {algo, env, label, mnemo, mean, std, budget}, as the report reads it.
    out += ",\n  \"paper_source\": " + JsonString(suite.paper->source) + ",\n  \"paper\": [";
    for (std::size_t i = 0; i < suite.paper->results.size(); ++i) {
      const PaperResult& r = suite.paper->results[i];
      out += fmt::format(
          "{}\n    {{\"algo\": {}, \"env\": {}, \"label\": {}, \"mnemo\": {}, \"mean\": {}, "
          "\"std\": {}, \"budget\": {}}}",
          i ? "," : "", JsonString(r.algo), JsonString(r.env), JsonString(r.label),
          r.mnemo ? "true" : "false", r.mean, r.std, JsonString(r.budget));
    }
    out += "\n  ]";
  }
  return out + "\n}\n";
}

}  // namespace mnemo::experiments
