#include "experiments/report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "core/errors.h"
#include "core/rng.h"
#include "experiments/svg.h"

namespace mnemo::experiments {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kAlphaWelch = 0.05;

// ---------------------------------------------------------------------------------------------
// Reading

std::optional<std::string> ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

json ReadJson(const fs::path& path) {
  const std::optional<std::string> text = ReadText(path);
  if (!text) ThrowInvalid(path.string(), "cannot be read (missing?)");
  try {
    return json::parse(*text);
  } catch (const json::exception& e) {
    ThrowInvalid(path.string(), std::string("is not valid JSON: ") + e.what());
  }
}

const json& Field(const json& object, const std::string& key, const std::string& where) {
  if (!object.is_object() || !object.contains(key)) ThrowInvalid(where + "." + key, "missing");
  return object.at(key);
}

std::string StringField(const json& object, const std::string& key, const std::string& where) {
  const json& v = Field(object, key, where);
  if (!v.is_string()) ThrowInvalid(where + "." + key, "must be a string, got " + v.dump());
  return v.get<std::string>();
}

std::int64_t IntField(const json& object, const std::string& key, const std::string& where) {
  const json& v = Field(object, key, where);
  if (!v.is_number_integer())
    ThrowInvalid(where + "." + key, "must be an integer, got " + v.dump());
  return v.get<std::int64_t>();
}

bool BoolField(const json& object, const std::string& key, const std::string& where) {
  const json& v = Field(object, key, where);
  if (!v.is_boolean()) ThrowInvalid(where + "." + key, "must be true or false, got " + v.dump());
  return v.get<bool>();
}

double OptionalNumber(const json& object, const std::string& key) {
  if (!object.is_object() || !object.contains(key) || !object.at(key).is_number()) return kNaN;
  return object.at(key).get<double>();
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream s(line);
  while (std::getline(s, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

// A numeric CSV: header names → columns; empty or unparsable entries are NaN.
struct Csv {
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;
  const std::vector<double>* Column(const std::string& name) const {
    for (std::size_t i = 0; i < names.size(); ++i)
      if (names[i] == name) return &columns[i];
    return nullptr;
  }
};

Csv ParseCsv(const std::string& text, const fs::path& path) {
  Csv csv;
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line)) ThrowInvalid(path.string(), "is empty (no header line)");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  csv.names = Split(line);
  csv.columns.resize(csv.names.size());
  int row = 1;
  while (std::getline(in, line)) {
    ++row;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::vector<std::string> cells = Split(line);
    if (cells.size() != csv.names.size())
      ThrowInvalid(path.string(), fmt::format("line {} has {} fields, the header has {}", row,
                                              cells.size(), csv.names.size()));
    for (std::size_t i = 0; i < cells.size(); ++i) {
      double v = kNaN;
      try {
        std::size_t used = 0;
        if (!cells[i].empty()) v = std::stod(cells[i], &used);
        if (used != cells[i].size()) v = kNaN;
      } catch (const std::exception&) {
        v = kNaN;
      }
      csv.columns[i].push_back(v);
    }
  }
  return csv;
}

// A cell as the report reads it back from a results folder (not suite.h's Cell, which is planned).
struct ReportedCell {
  json entry;  // the manifest's entry, for the duplicate check
  std::string id, algo, env, pair, dir_rel;
  bool mnemo = false;
  std::int64_t seed = 0, steps = 0;
  fs::path dir;
  std::string source;  // the folder it was read from (its name)
  std::string status = "not run";
  double wall_seconds = kNaN;
  std::int64_t attempts = 0;
  std::vector<double> eval_step, eval_return;
  Csv progress;
  double final_score = kNaN;
  int final_k = 0;
  // the bytes compared when the id appears twice
  std::string cell_json, eval_csv, progress_csv;
};

struct PaperNumber {
  std::string algo, env;
  bool mnemo = false;
  double mean = kNaN, std = kNaN;
  std::string budget;
};

std::string FolderName(const fs::path& p) {
  fs::path n = p.lexically_normal();
  if (n.filename().empty()) n = n.parent_path();
  std::string name = n.filename().string();
  return name.empty() ? p.string() : name;
}

void LoadCellFiles(ReportedCell& cell, int final_evaluations) {
  const fs::path cell_json = cell.dir / "cell.json";
  const std::optional<std::string> cj = ReadText(cell_json);
  if (!cj) return;  // not run in this folder
  cell.cell_json = *cj;
  const json status = ReadJson(cell_json);
  cell.status = StringField(status, "status", cell_json.string());
  if (cell.status != "done" && cell.status != "running" && cell.status != "failed")
    ThrowInvalid(cell_json.string() + ".status",
                 "must be done, running or failed, got \"" + cell.status + "\"");
  cell.wall_seconds = OptionalNumber(status, "wall_seconds");
  const double attempts = OptionalNumber(status, "attempts");
  cell.attempts = std::isfinite(attempts) ? static_cast<std::int64_t>(attempts) : 0;

  const fs::path eval_path = cell.dir / "eval.csv";
  const std::optional<std::string> eval = ReadText(eval_path);
  if (!eval) {
    if (cell.status == "done")
      ThrowInvalid(eval_path.string(),
                   "missing, but " + cell_json.string() + " says the cell is done");
  } else {
    cell.eval_csv = *eval;
    const Csv csv = ParseCsv(*eval, eval_path);
    const std::vector<double>* step = csv.Column("step");
    const std::vector<double>* ret = csv.Column("mean_return");
    if (step == nullptr || ret == nullptr)
      ThrowInvalid(eval_path.string(), "needs the columns step and mean_return");
    for (std::size_t i = 0; i < step->size(); ++i) {
      if (!std::isfinite((*step)[i]))
        ThrowInvalid(eval_path.string(), fmt::format("row {}: step is not a number", i + 2));
      cell.eval_step.push_back((*step)[i]);
      cell.eval_return.push_back((*ret)[i]);
    }
    if (cell.status == "done" && cell.eval_step.empty())
      ThrowInvalid(eval_path.string(), "has no evaluation rows, but the cell is done");
  }
  const fs::path progress_path = cell.dir / "progress.csv";
  if (const std::optional<std::string> progress = ReadText(progress_path)) {
    cell.progress_csv = *progress;
    cell.progress = ParseCsv(*progress, progress_path);
  }
  if (!cell.eval_return.empty()) {
    // final score = mean of the last K evaluations' mean_return
    const std::size_t k = std::min<std::size_t>(cell.eval_return.size(), final_evaluations);
    double sum = 0.0;
    for (std::size_t i = cell.eval_return.size() - k; i < cell.eval_return.size(); ++i)
      sum += cell.eval_return[i];
    cell.final_score = sum / static_cast<double>(k);
    cell.final_k = static_cast<int>(k);
  }
}

// A done cell with a finite final score (a diverged evaluation's NaN keeps it out).
bool InStatistics(const ReportedCell& c) {
  return c.status == "done" && std::isfinite(c.final_score);
}

struct Results {
  std::vector<std::string> suites, folders;
  std::map<std::string, ReportedCell> cells;  // by id
  std::vector<PaperNumber> paper;
  std::set<std::string> paper_sources;  // the manifests' "paper_source" texts
};

Results Load(const ReportOptions& options) {
  Results results;
  std::set<std::string> paper_seen;
  for (const fs::path& input : options.inputs) {
    const fs::path manifest_path = input / "manifest.json";
    if (!fs::is_directory(input))
      ThrowInvalid("DIR", "\"" + input.string() + "\" is not a directory");
    if (!fs::exists(manifest_path))
      ThrowInvalid(manifest_path.string(), "missing: is \"" + input.string() +
                                               "\" a folder written by `mnemo experiment run`?");
    const json manifest = ReadJson(manifest_path);
    const std::string where = manifest_path.string();
    const std::string suite = StringField(manifest, "suite", where);
    if (std::find(results.suites.begin(), results.suites.end(), suite) == results.suites.end())
      results.suites.push_back(suite);
    results.folders.push_back(FolderName(input));
    const json& cells = Field(manifest, "cells", where);
    if (!cells.is_array()) ThrowInvalid(where + ".cells", "must be a list");
    for (std::size_t i = 0; i < cells.size(); ++i) {
      const json& e = cells[i];
      const std::string w = fmt::format("{}.cells[{}]", where, i);
      ReportedCell c;
      c.entry = e;
      c.id = StringField(e, "id", w);
      c.algo = StringField(e, "algo", w);
      c.env = StringField(e, "env", w);
      c.mnemo = BoolField(e, "mnemo", w);
      c.seed = IntField(e, "seed", w);
      c.steps = IntField(e, "steps", w);
      c.pair = StringField(e, "pair", w);
      c.dir_rel = StringField(e, "dir", w);
      if (c.id.empty()) ThrowInvalid(w + ".id", "is empty");
      if (fs::path(c.dir_rel).is_absolute() || c.dir_rel.find("..") != std::string::npos)
        ThrowInvalid(w + ".dir",
                     "must be a relative path inside the folder, got \"" + c.dir_rel + "\"");
      c.dir = input / c.dir_rel;
      c.source = FolderName(input);
      LoadCellFiles(c, options.final_evaluations);
      auto it = results.cells.find(c.id);
      if (it == results.cells.end()) {
        results.cells.emplace(c.id, std::move(c));
        continue;
      }
      ReportedCell& old = it->second;
      if (old.entry != c.entry)
        ThrowInvalid(w, "cell \"" + c.id + "\" is listed differently in " + old.source + " and " +
                            c.source + ": " + old.entry.dump() + " vs " + e.dump());
      const bool old_ran = !old.cell_json.empty(), new_ran = !c.cell_json.empty();
      if (old_ran && new_ran) {
        const char* differs = old.cell_json != c.cell_json         ? "cell.json"
                              : old.eval_csv != c.eval_csv         ? "eval.csv"
                              : old.progress_csv != c.progress_csv ? "progress.csv"
                                                                   : nullptr;
        if (differs != nullptr)
          ThrowInvalid(w, "cell \"" + c.id + "\" appears in " + old.source + " and in " + c.source +
                              " with different results (" + differs + " differs): keep one copy");
      } else if (new_ran) {
        old = std::move(c);
      }
    }
    if (manifest.contains("paper_source") && manifest.at("paper_source").is_string())
      results.paper_sources.insert(manifest.at("paper_source").get<std::string>());
    if (manifest.contains("paper")) {
      const json& paper = manifest.at("paper");
      if (!paper.is_array()) ThrowInvalid(where + ".paper", "must be a list");
      for (std::size_t i = 0; i < paper.size(); ++i) {
        const json& p = paper[i];
        const std::string w = fmt::format("{}.paper[{}]", where, i);
        PaperNumber n;
        n.algo = StringField(p, "algo", w);
        n.env = StringField(p, "env", w);
        n.mnemo = BoolField(p, "mnemo", w);
        n.mean = OptionalNumber(p, "mean");
        n.std = OptionalNumber(p, "std");
        if (!std::isfinite(n.mean)) ThrowInvalid(w + ".mean", "must be a number");
        if (p.contains("budget"))
          n.budget = p.at("budget").is_string() ? p.at("budget").get<std::string>()
                                                : p.at("budget").dump();
        const std::string key = n.algo + "|" + n.env + "|" + (n.mnemo ? "1" : "0");
        if (paper_seen.insert(key).second) results.paper.push_back(n);
      }
    }
  }
  std::sort(results.folders.begin(), results.folders.end());
  std::sort(results.suites.begin(), results.suites.end());
  return results;
}

// ---------------------------------------------------------------------------------------------
// Statistics per pair

struct Arm {
  std::vector<const ReportedCell*> done;
  std::vector<double> scores;
  double mean = kNaN, std = kNaN, iqm = kNaN, wall = kNaN;
};

struct PairStats {
  std::string key, algo, env;
  std::int64_t steps = 0;
  Arm base, twin;
  double poi = kNaN;
  Interval poi_ci{kNaN, kNaN};
  WelchResult welch;
  bool welch_run = false;
  std::string verdict;
  double overhead = kNaN;
  std::vector<double> norm_base, norm_twin;  // min–max normalised scores
};

void FillArm(Arm& arm) {
  double wall_sum = 0.0;
  int walls = 0;
  for (const ReportedCell* c : arm.done) {
    arm.scores.push_back(c->final_score);
    if (std::isfinite(c->wall_seconds)) wall_sum += c->wall_seconds, ++walls;
  }
  if (!arm.scores.empty()) {
    arm.mean = Mean(arm.scores);
    arm.std = SampleStd(arm.scores);
    arm.iqm = InterquartileMean(arm.scores);
  }
  if (walls == static_cast<int>(arm.done.size()) && walls > 0) arm.wall = wall_sum / walls;
}

std::vector<PairStats> PairStatistics(const Results& results, const ReportOptions& options) {
  std::map<std::string, PairStats> pairs;
  for (const auto& [id, c] : results.cells) {
    PairStats& p = pairs[c.pair];
    p.key = c.pair;
    p.algo = c.algo;
    p.env = c.env;
    p.steps = std::max(p.steps, c.steps);
    if (InStatistics(c)) (c.mnemo ? p.twin : p.base).done.push_back(&c);
  }
  std::vector<PairStats> out;
  for (auto& [key, p] : pairs) {
    FillArm(p.base);
    FillArm(p.twin);
    if (!p.base.scores.empty() && !p.twin.scores.empty()) {
      p.poi = ProbabilityOfImprovement({p.twin.scores}, {p.base.scores});
      Rng rng(options.seed);
      p.poi_ci = ProbabilityOfImprovementInterval({p.twin.scores}, {p.base.scores},
                                                  options.bootstrap, rng);
      if (p.base.scores.size() >= 2 && p.twin.scores.size() >= 2) {
        p.welch = WelchTTest(p.twin.scores, p.base.scores);
        p.welch_run = true;
      }
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (double v : p.base.scores) lo = std::min(lo, v), hi = std::max(hi, v);
      for (double v : p.twin.scores) lo = std::min(lo, v), hi = std::max(hi, v);
      auto norm = [&](double v) { return hi > lo ? (v - lo) / (hi - lo) : 0.5; };
      for (double v : p.base.scores) p.norm_base.push_back(norm(v));
      for (double v : p.twin.scores) p.norm_twin.push_back(norm(v));
    }
    const bool evidence = p.welch_run && p.welch.defined && p.welch.p < kAlphaWelch;
    if (p.base.scores.empty() || p.twin.scores.empty())
      p.verdict = "no comparison (an arm has no finished run)";
    else if (evidence && p.poi_ci.lo > 0.5 && p.twin.mean > p.base.mean)
      p.verdict = "helps";
    else if (evidence && p.poi_ci.hi < 0.5 && p.twin.mean < p.base.mean)
      p.verdict = "hurts";
    else if (!p.welch_run)
      p.verdict = "no evidence at this budget (fewer than 2 runs in an arm)";
    else
      p.verdict = "no evidence at this budget";
    if (std::isfinite(p.base.wall) && std::isfinite(p.twin.wall) && p.base.wall > 0.0)
      p.overhead = p.twin.wall / p.base.wall - 1.0;  // +Mnemo / baseline − 1
    if (!p.base.done.empty() || !p.twin.done.empty()) out.push_back(std::move(p));
  }
  return out;
}

struct AggregateRow {
  std::string group;  // an algorithm, or "all"
  int tasks = 0, runs_base = 0, runs_twin = 0;
  double iqm_base = kNaN, iqm_twin = kNaN, poi = kNaN;
  Interval iqm_base_ci{kNaN, kNaN}, iqm_twin_ci{kNaN, kNaN}, poi_ci{kNaN, kNaN};
  TaskScores base, twin;
};

std::vector<AggregateRow> Aggregates(const std::vector<PairStats>& pairs,
                                     const ReportOptions& options) {
  std::map<std::string, AggregateRow> groups;
  AggregateRow all;
  all.group = "all";
  std::set<std::string> algos;
  for (const PairStats& p : pairs) {
    if (p.norm_base.empty() || p.norm_twin.empty()) continue;
    AggregateRow& g = groups[p.algo];
    g.group = p.algo;
    algos.insert(p.algo);
    for (AggregateRow* r : {&g, &all}) {
      r->base.push_back(p.norm_base);
      r->twin.push_back(p.norm_twin);
    }
  }
  std::vector<AggregateRow> out;
  for (auto& [name, g] : groups) out.push_back(std::move(g));
  if (algos.size() > 1) out.push_back(std::move(all));
  for (AggregateRow& r : out) {
    r.tasks = static_cast<int>(r.base.size());
    r.runs_base = static_cast<int>(Pooled(r.base).size());
    r.runs_twin = static_cast<int>(Pooled(r.twin).size());
    r.iqm_base = AggregateIqm(r.base);
    r.iqm_twin = AggregateIqm(r.twin);
    r.poi = ProbabilityOfImprovement(r.twin, r.base);
    Rng a(options.seed), b(options.seed + 1), c(options.seed + 2);
    r.iqm_base_ci = AggregateIqmInterval(r.base, options.bootstrap, a);
    r.iqm_twin_ci = AggregateIqmInterval(r.twin, options.bootstrap, b);
    r.poi_ci = ProbabilityOfImprovementInterval(r.twin, r.base, options.bootstrap, c);
  }
  return out;
}

// A learning curve of one arm: the steps every done seed evaluated, mean and 95% t-interval.
struct Curve {
  std::vector<double> step, mean, lo, hi;
  std::vector<int> n;
};

Curve LearningCurve(const Arm& arm) {
  Curve curve;
  if (arm.done.empty()) return curve;
  std::vector<double> steps = arm.done.front()->eval_step;
  for (const ReportedCell* c : arm.done) {
    std::vector<double> keep;
    for (double s : steps)
      if (std::find(c->eval_step.begin(), c->eval_step.end(), s) != c->eval_step.end())
        keep.push_back(s);
    steps = std::move(keep);
  }
  for (double s : steps) {
    std::vector<double> values;
    for (const ReportedCell* c : arm.done) {
      const auto at = std::find(c->eval_step.begin(), c->eval_step.end(), s) - c->eval_step.begin();
      if (std::isfinite(c->eval_return[at])) values.push_back(c->eval_return[at]);
    }
    if (values.empty()) continue;
    const Interval ci = MeanInterval(values, 0.95);
    curve.step.push_back(s);
    curve.mean.push_back(Mean(values));
    curve.lo.push_back(ci.lo);
    curve.hi.push_back(ci.hi);
    curve.n.push_back(static_cast<int>(values.size()));
  }
  return curve;
}

// ---------------------------------------------------------------------------------------------
// Diagnostics

struct Diagnostic {
  std::string column;
  std::string meaning;
};

// The columns agents/train writes (trainer.cc, on_policy_trainer.cc ProgressHeader).
const std::vector<Diagnostic>& Diagnostics() {
  static const std::vector<Diagnostic> kList = {
      {"mnemo_fused_variance", "variance of the fused action-gradients"},
      {"mnemo_instantaneous_variance", "variance of the instantaneous action-gradients"},
      {"mnemo_beta", "β_t, the adaptive gate (mean over the batch; eq. 10)"},
      {"mnemo_lambda", "λ_t, the memory weight (eq. 11)"},
      {"mnemo_retrieval_distance", "mean retrieval distance"},
      {"mnemo_nearest_distance", "nearest-neighbour distance"},
      {"mnemo_memory_size", "memory entries"},
      {"mnemo_w2", "W2 between the policy and the alignment"},
      {"mnemo_kl_align_old", "KL(alignment ‖ old policy)"},
      {"mnemo_kl_old_align", "KL(old policy ‖ alignment)"},
      {"mnemo_anchor_entropy", "entropy of the anchor"},
      {"mnemo_policy_entropy", "entropy of the policy (Mnemo-π)"},
      {"entropy", "policy entropy (PPO's own log)"},
      {"mnemo_failures", "alignment failures"},
  };
  return kList;
}

bool KnownDiagnostic(const std::string& name) {
  for (const Diagnostic& d : Diagnostics())
    if (name == d.column) return true;
  return false;
}

struct DiagnosticRow {
  std::string pair;
  bool mnemo = false;
  std::string column, meaning;
  int cells = 0, rows = 0;
  double mean = kNaN, p10 = kNaN, median = kNaN, p90 = kNaN;
};

double Quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto b = static_cast<std::size_t>(std::floor(pos));
  const std::size_t a = std::min(b + 1, v.size() - 1);
  return v[b] + (pos - static_cast<double>(b)) * (v[a] - v[b]);
}

std::vector<DiagnosticRow> DiagnosticRows(const std::vector<PairStats>& pairs) {
  std::vector<DiagnosticRow> out;
  for (const PairStats& p : pairs) {
    for (const Arm* arm : {&p.base, &p.twin}) {
      // The known columns, then any other mnemo_* column a trainer logs (e.g. a new one).
      std::vector<Diagnostic> columns = Diagnostics();
      std::set<std::string> others;
      for (const ReportedCell* c : arm->done)
        for (const std::string& name : c->progress.names)
          if (name.rfind("mnemo_", 0) == 0 && name != "mnemo_active" && !KnownDiagnostic(name))
            others.insert(name);
      for (const std::string& name : others) columns.push_back({name, "(not described here)"});
      for (const Diagnostic& d : columns) {
        DiagnosticRow row;
        row.pair = p.key;
        row.mnemo = arm == &p.twin;
        row.column = d.column;
        row.meaning = d.meaning;
        std::vector<double> values;
        for (const ReportedCell* c : arm->done) {
          const std::vector<double>* col = c->progress.Column(d.column);
          if (col == nullptr) continue;
          // Mnemo-π logs zeros while it is inactive (mnemo_active = 0): those rows are skipped.
          const std::vector<double>* active = c->progress.Column("mnemo_active");
          ++row.cells;
          for (std::size_t i = 0; i < col->size(); ++i) {
            if (active != nullptr && d.column.rfind("mnemo_", 0) == 0 && !((*active)[i] > 0.0))
              continue;
            if (std::isfinite((*col)[i])) values.push_back((*col)[i]);
          }
        }
        if (row.cells == 0) continue;
        row.rows = static_cast<int>(values.size());
        if (!values.empty()) {
          row.mean = Mean(values);
          row.p10 = Quantile(values, 0.1);
          row.median = Quantile(values, 0.5);
          row.p90 = Quantile(values, 0.9);
        }
        out.push_back(row);
      }
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Writing

std::string G(double v) {  // CSV numbers: 10 significant digits, "nan" for missing
  if (!std::isfinite(v)) return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
  if (v == 0.0) v = 0.0;  // no "-0"
  return fmt::format("{:.10g}", v);
}

std::string F(double v, int digits) {  // report numbers
  if (!std::isfinite(v)) return "n/a";
  std::string s = fmt::format("{:.{}f}", v, digits);
  if (s.find_first_not_of("-0.") == std::string::npos && s[0] == '-') s.erase(0, 1);
  return s;
}

std::string P(double p) {  // p-values
  if (!std::isfinite(p)) return "n/a";
  if (p < 1e-4) return "<0.0001";
  return fmt::format("{:.4f}", p);
}

std::string Slug(const std::string& s) {
  std::string out;
  for (char c : s)
    out += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '.') ? c : '_';
  return out;
}

std::string Label(const std::string& algo, bool mnemo) {
  if (algo == "all") return mnemo ? "all tasks, +Mnemo" : "all tasks, baseline";
  std::string a = algo;
  for (char& c : a) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return mnemo ? a + "+Mnemo" : a;
}

// "TD3 on Hopper-v5" for a pair key (a markdown table cannot hold the key's '|').
std::string PairTitle(const std::string& key, const std::vector<PairStats>& pairs) {
  for (const PairStats& p : pairs)
    if (p.key == key) return Label(p.algo, false) + " on " + p.env;
  return key;
}

bool IsDeterministicFamily(const std::string& algo) {
  return algo == "ddpg" || algo == "td3";
}

void WriteFile(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) ThrowInvalid("out", "cannot write \"" + tmp.string() + "\"");
    out << text;
    out.close();
    if (!out) ThrowInvalid("out", "writing \"" + tmp.string() + "\" failed");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec)
    ThrowInvalid("out", "cannot rename \"" + tmp.string() + "\" to \"" + path.string() +
                            "\": " + ec.message());
}

const PaperNumber* FindPaper(const Results& r,
                             const std::string& algo,
                             const std::string& env,
                             bool mnemo) {
  for (const PaperNumber& n : r.paper)
    if (n.algo == algo && n.env == env && n.mnemo == mnemo) return &n;
  return nullptr;
}

std::string MeanStd(double mean, double std, bool bold, int n) {
  if (!std::isfinite(mean)) return "—";
  std::string m = F(mean, 1);
  if (bold) m = "**" + m + "**";
  std::string s = m + " ± " + F(std, 1);
  if (n >= 0) s += fmt::format(" (n={})", n);
  return s;
}

}  // namespace

void ReportOptions::Validate() const {
  if (inputs.empty()) ThrowInvalid("DIR", "give at least one result folder");
  if (final_evaluations < 1)
    ThrowInvalid("final_evaluations", "must be >= 1, got " + std::to_string(final_evaluations));
  WithFieldPrefix("bootstrap", [&] { bootstrap.Validate(); });
}

ReportSummary WriteReport(const ReportOptions& options) {
  options.Validate();
  const Results results = Load(options);
  const std::vector<PairStats> pairs = PairStatistics(results, options);
  const std::vector<AggregateRow> aggregates = Aggregates(pairs, options);
  const std::vector<DiagnosticRow> diagnostics = DiagnosticRows(pairs);

  const fs::path out_dir = options.out.empty() ? options.inputs.front() : options.out;
  const fs::path fig_dir = out_dir / "figures";
  std::error_code ec;
  fs::create_directories(fig_dir, ec);
  if (ec) ThrowInvalid("out", "cannot create \"" + fig_dir.string() + "\": " + ec.message());
  for (const auto& entry : fs::directory_iterator(fig_dir))  // figures of an older report
    if (entry.path().extension() == ".svg") fs::remove(entry.path());

  ReportSummary summary;
  summary.cells = static_cast<int>(results.cells.size());
  summary.pairs = static_cast<int>(pairs.size());

  // summary.csv: one row per cell.
  std::string csv =
      "id,pair,algo,env,mnemo,seed,steps,status,source,final_score,final_k,last_step,wall_seconds,"
      "attempts\n";
  int running = 0, failed = 0, not_run = 0, done_nan = 0;
  for (const auto& [id, c] : results.cells) {
    summary.done += InStatistics(c);
    done_nan += c.status == "done" && !InStatistics(c);
    running += c.status == "running";
    failed += c.status == "failed";
    not_run += c.status == "not run";
    csv += fmt::format(
        "{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", id, c.pair, c.algo, c.env, c.mnemo ? 1 : 0,
        c.seed, c.steps, c.status, c.cell_json.empty() ? "" : c.source, G(c.final_score), c.final_k,
        c.eval_step.empty() ? "" : G(c.eval_step.back()), G(c.wall_seconds), c.attempts);
  }
  WriteFile(out_dir / "summary.csv", csv);

  csv =
      "pair,algo,env,steps,n_base,n_mnemo,mean_base,std_base,mean_mnemo,std_mnemo,iqm_base,"
      "iqm_mnemo,poi,poi_lo,poi_hi,welch_t,welch_df,welch_p,verdict,wall_base,wall_mnemo,"
      "overhead\n";
  for (const PairStats& p : pairs)
    csv += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", p.key,
                       p.algo, p.env, p.steps, p.base.scores.size(), p.twin.scores.size(),
                       G(p.base.mean), G(p.base.std), G(p.twin.mean), G(p.twin.std), G(p.base.iqm),
                       G(p.twin.iqm), G(p.poi), G(p.poi_ci.lo), G(p.poi_ci.hi),
                       G(p.welch_run ? p.welch.t : kNaN), G(p.welch_run ? p.welch.df : kNaN),
                       G(p.welch_run ? p.welch.p : kNaN), p.verdict, G(p.base.wall), G(p.twin.wall),
                       G(p.overhead));
  WriteFile(out_dir / "stats.csv", csv);

  csv =
      "group,tasks,runs_base,runs_mnemo,iqm_base,iqm_base_lo,iqm_base_hi,iqm_mnemo,iqm_mnemo_lo,"
      "iqm_mnemo_hi,poi,poi_lo,poi_hi\n";
  for (const AggregateRow& r : aggregates)
    csv += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{}\n", r.group, r.tasks, r.runs_base,
                       r.runs_twin, G(r.iqm_base), G(r.iqm_base_ci.lo), G(r.iqm_base_ci.hi),
                       G(r.iqm_twin), G(r.iqm_twin_ci.lo), G(r.iqm_twin_ci.hi), G(r.poi),
                       G(r.poi_ci.lo), G(r.poi_ci.hi));
  WriteFile(out_dir / "aggregate.csv", csv);

  // Performance profiles on the normalised scores, τ = 0, 0.01, ..., 1.
  std::vector<double> taus;
  for (int i = 0; i <= 100; ++i) taus.push_back(i / 100.0);
  LinePlot profile_plot;
  profile_plot.title = "Performance profile (min–max normalised final scores, per task)";
  profile_plot.x_label = "normalised score τ";
  profile_plot.y_label = "fraction of runs with score > τ";
  csv = "group,mnemo,tau,fraction\n";
  for (std::size_t g = 0; g < aggregates.size(); ++g) {
    const AggregateRow& r = aggregates[g];
    if (r.group == "all") continue;
    for (bool mnemo : {false, true}) {
      const std::vector<double> f = PerformanceProfile(Pooled(mnemo ? r.twin : r.base), taus);
      for (std::size_t i = 0; i < taus.size(); ++i)
        csv += fmt::format("{},{},{},{}\n", r.group, mnemo ? 1 : 0, G(taus[i]), G(f[i]));
      PlotSeries s;
      s.label = Label(r.group, mnemo);
      s.color = PaletteColor(g);
      s.dashed = !mnemo;
      s.x = taus;
      s.y = f;
      profile_plot.series.push_back(std::move(s));
    }
  }
  WriteFile(out_dir / "profile.csv", csv);

  // Learning curves.
  csv = "pair,mnemo,step,seeds,mean_return,ci_lo,ci_hi\n";
  std::vector<std::pair<const PairStats*, std::string>> curve_files;
  for (const PairStats& p : pairs) {
    LinePlot plot;
    plot.title = fmt::format("{} on {}: evaluation return (mean and 95% CI over seeds)",
                             Label(p.algo, false), p.env);
    plot.x_label = "environment steps";
    plot.y_label = "mean evaluation return";
    for (bool mnemo : {false, true}) {
      const Arm& arm = mnemo ? p.twin : p.base;
      const Curve c = LearningCurve(arm);
      for (std::size_t i = 0; i < c.step.size(); ++i)
        csv += fmt::format("{},{},{},{},{},{},{}\n", p.key, mnemo ? 1 : 0, G(c.step[i]), c.n[i],
                           G(c.mean[i]), G(c.lo[i]), G(c.hi[i]));
      if (c.step.empty()) continue;
      PlotSeries s;
      s.label = fmt::format("{} ({} seeds)", Label(p.algo, mnemo), arm.done.size());
      s.color = PaletteColor(mnemo ? 1 : 0);
      s.dashed = !mnemo;
      s.x = c.step;
      s.y = c.mean;
      s.band_lo = c.lo;
      s.band_hi = c.hi;
      plot.series.push_back(std::move(s));
    }
    const std::string name = "curve_" + Slug(p.algo) + "_" + Slug(p.env) + ".svg";
    WriteFile(fig_dir / name, RenderLinePlot(plot));
    summary.figures.push_back(fig_dir / name);
    curve_files.emplace_back(&p, name);
  }
  WriteFile(out_dir / "curves.csv", csv);

  const bool have_aggregate = !aggregates.empty();
  if (have_aggregate) {
    WriteFile(fig_dir / "performance_profile.svg", RenderLinePlot(profile_plot));
    summary.figures.push_back(fig_dir / "performance_profile.svg");
    IntervalPlot iqm_plot;
    iqm_plot.title = "Aggregate IQM of normalised scores (95% stratified-bootstrap CI)";
    iqm_plot.x_label = "interquartile mean (0 = worst run of the task, 1 = best)";
    for (std::size_t g = 0; g < aggregates.size(); ++g) {
      const AggregateRow& r = aggregates[g];
      const std::string& color = r.group == "all" ? PaletteColor(6) : PaletteColor(g);
      iqm_plot.rows.push_back(
          {Label(r.group, false), color, r.iqm_base, r.iqm_base_ci.lo, r.iqm_base_ci.hi});
      iqm_plot.rows.push_back(
          {Label(r.group, true), color, r.iqm_twin, r.iqm_twin_ci.lo, r.iqm_twin_ci.hi});
    }
    WriteFile(fig_dir / "aggregate_iqm.svg", RenderIntervalPlot(iqm_plot));
    summary.figures.push_back(fig_dir / "aggregate_iqm.svg");
  }

  csv = "pair,mnemo,column,cells,rows,mean,p10,median,p90\n";
  for (const DiagnosticRow& d : diagnostics)
    csv += fmt::format("{},{},{},{},{},{},{},{},{}\n", d.pair, d.mnemo ? 1 : 0, d.column, d.cells,
                       d.rows, G(d.mean), G(d.p10), G(d.median), G(d.p90));
  WriteFile(out_dir / "diagnostics.csv", csv);

  // REPORT.md
  std::string md;
  auto line = [&md](const std::string& s = "") { md += s + "\n"; };
  std::string suites;
  for (const std::string& s : results.suites) suites += (suites.empty() ? "" : ", ") + s;
  std::string folders;
  for (const std::string& f : results.folders) folders += (folders.empty() ? "`" : ", `") + f + "`";
  line("# Experiment report: " + suites);
  line();
  line(fmt::format("Written by `mnemo experiment report` from {} result folder{}: {}.",
                   results.folders.size(), results.folders.size() == 1 ? "" : "s", folders));
  line(fmt::format(
      "Cells: {} listed, {} done, {} running, {} failed, {} not run{}. Only done cells enter the "
      "statistics.",
      summary.cells, summary.done, running, failed, not_run,
      done_nan == 0 ? "" : fmt::format(", {} done without a finite final score", done_nan)));
  line();
  line(
      fmt::format("Every number below is a row of a CSV next to this file: `summary.csv` (per "
                  "cell), `stats.csv` (per "
                  "task), `aggregate.csv`, `profile.csv`, `curves.csv`, `diagnostics.csv`. The "
                  "**final score** of a cell "
                  "is the mean of the `mean_return` of its last {} evaluations in `eval.csv` "
                  "(fewer if the run has "
                  "fewer; column `final_k`). Bootstrap: {} resamples, seed {}.",
                  options.final_evaluations, options.bootstrap.resamples, options.seed));
  line();

  line("## Results in the paper's layout");
  line();
  line(
      "Mean ± std over seeds of the final score (n = seeds); the better mean of each pair in "
      "bold.");
  if (results.paper.empty())
    line("The manifest carries none of the paper's own numbers, so only this run's are shown.");
  else
    line(
        "The **paper** columns are the paper's own numbers (Tables 1–2) as the manifest carries "
        "them, "
        "with the paper's budget. They are **not comparable** with this run's when the budgets (or "
        "the implementations) differ: they are shown for orientation only.");
  for (const std::string& source : results.paper_sources)
    line("Source of the paper's numbers: " + source + ".");
  line();
  line(
      "| Task | Algorithm | Budget (steps) | Baseline | +Mnemo | Paper: baseline | Paper: +Mnemo | "
      "Paper budget |");
  line("|---|---|---|---|---|---|---|---|");
  for (const PairStats& p : pairs) {
    const bool base_best =
        std::isfinite(p.base.mean) && (!std::isfinite(p.twin.mean) || p.base.mean >= p.twin.mean);
    const bool twin_best =
        std::isfinite(p.twin.mean) && (!std::isfinite(p.base.mean) || p.twin.mean >= p.base.mean);
    const PaperNumber* pb = FindPaper(results, p.algo, p.env, false);
    const PaperNumber* pt = FindPaper(results, p.algo, p.env, true);
    const bool pb_best = pb != nullptr && (pt == nullptr || pb->mean >= pt->mean);
    const bool pt_best = pt != nullptr && (pb == nullptr || pt->mean >= pb->mean);
    std::string budget = pb != nullptr ? pb->budget : pt != nullptr ? pt->budget : "";
    line(fmt::format(
        "| {} | {} | {} | {} | {} | {} | {} | {} |", p.env, Label(p.algo, false), p.steps,
        MeanStd(p.base.mean, p.base.std, base_best, static_cast<int>(p.base.scores.size())),
        MeanStd(p.twin.mean, p.twin.std, twin_best, static_cast<int>(p.twin.scores.size())),
        pb ? MeanStd(pb->mean, pb->std, pb_best, -1) : "—",
        pt ? MeanStd(pt->mean, pt->std, pt_best, -1) : "—", budget.empty() ? "—" : budget));
  }
  line();

  line("## Does Mnemo help? Statistics per task");
  line();
  line(
      "IQM = interquartile mean of the final scores over seeds (with fewer than 4 seeds nothing is "
      "trimmed and it equals the mean). P(+Mnemo > baseline) = the probability that a random "
      "+Mnemo run "
      "beats a random baseline run (Mann–Whitney form, ties count ½), with a 95% "
      "percentile-bootstrap "
      "interval (seeds resampled within each arm). Welch's t-test is two-sided (t > 0: +Mnemo "
      "higher).");
  line();
  line(
      "**Rule**: *helps* when the interval of P(+Mnemo > baseline) lies entirely above 0.5 **and** "
      "Welch's p < 0.05; *hurts* when it lies entirely below 0.5 and p < 0.05; otherwise *no "
      "evidence at "
      "this budget*. With 3 seeds an arm can be separated and still miss p < 0.05: the rule asks "
      "for both.");
  line();
  line(
      "| Task | Algorithm | IQM baseline | IQM +Mnemo | P(+Mnemo > baseline) [95% CI] | Welch t | "
      "df | p | Verdict |");
  line("|---|---|---|---|---|---|---|---|---|");
  for (const PairStats& p : pairs)
    line(fmt::format("| {} | {} | {} | {} | {} [{}, {}] | {} | {} | {} | {} |", p.env,
                     Label(p.algo, false), F(p.base.iqm, 1), F(p.twin.iqm, 1), F(p.poi, 2),
                     F(p.poi_ci.lo, 2), F(p.poi_ci.hi, 2), p.welch_run ? F(p.welch.t, 2) : "n/a",
                     p.welch_run ? F(p.welch.df, 1) : "n/a", p.welch_run ? P(p.welch.p) : "n/a",
                     p.verdict));
  line();
  for (const PairStats& p : pairs) {
    std::string sentence;
    if (p.verdict == "helps" || p.verdict == "hurts")
      sentence = fmt::format("Mnemo **{}** {} on {} at {} steps (P = {}, p = {}).", p.verdict,
                             Label(p.algo, false), p.env, p.steps, F(p.poi, 2), P(p.welch.p));
    else
      sentence =
          fmt::format("{} on {} at {} steps: {}.", Label(p.algo, false), p.env, p.steps, p.verdict);
    line("- " + sentence);
  }
  line();

  line("## Aggregate over tasks");
  line();
  if (!have_aggregate) {
    line("No task has finished runs in both arms: no aggregate.");
  } else {
    line(
        "Scores are min–max normalised per task over every done run of both arms (0 = the task's "
        "worst run, "
        "1 = its best), so tasks weigh alike; the normalisation is relative to these runs, not to "
        "a "
        "reference score. Intervals: 95% stratified bootstrap (tasks are strata, seeds resampled "
        "within "
        "each task; Agarwal et al. 2021).");
    line();
    line(
        "| Group | Tasks | IQM baseline [95% CI] | IQM +Mnemo [95% CI] | P(+Mnemo > baseline) [95% "
        "CI] |");
    line("|---|---|---|---|---|");
    for (const AggregateRow& r : aggregates)
      line(fmt::format("| {} | {} | {} [{}, {}] | {} [{}, {}] | {} [{}, {}] |",
                       r.group == "all" ? "all algorithms" : Label(r.group, false), r.tasks,
                       F(r.iqm_base, 2), F(r.iqm_base_ci.lo, 2), F(r.iqm_base_ci.hi, 2),
                       F(r.iqm_twin, 2), F(r.iqm_twin_ci.lo, 2), F(r.iqm_twin_ci.hi, 2),
                       F(r.poi, 2), F(r.poi_ci.lo, 2), F(r.poi_ci.hi, 2)));
    line();
    line("![Aggregate IQM](figures/aggregate_iqm.svg)");
    line();
    line("![Performance profile](figures/performance_profile.svg)");
    line();
    line(
        "The performance profile plots, for each τ, the fraction of runs whose normalised score "
        "exceeds τ "
        "(dashed: baseline).");
  }
  line();

  line("## Learning curves");
  line();
  line(
      "Mean evaluation return over the done seeds at the steps every seed evaluated, with a 95% "
      "Student-t "
      "interval of the mean (dashed: baseline). Data: `curves.csv`.");
  line();
  for (const auto& [p, name] : curve_files)
    line(fmt::format("![{} on {}](figures/{})", Label(p->algo, false), p->env, name));
  line();

  line("## Diagnostics of the theory");
  line();
  line(
      "From the `progress.csv` columns of the done cells, pooled over log rows and seeds (Mnemo-π "
      "rows "
      "with `mnemo_active = 0` skipped). Data: `diagnostics.csv`.");
  line();
  if (!diagnostics.empty()) {
    line("| Task | Arm | Column | Meaning | Rows | Mean | p10 | Median | p90 |");
    line("|---|---|---|---|---|---|---|---|---|");
    for (const DiagnosticRow& d : diagnostics) {
      line(fmt::format("| {} | {} | `{}` | {} | {} | {} | {} | {} | {} |", PairTitle(d.pair, pairs),
                       d.mnemo ? "+Mnemo" : "baseline", d.column, d.meaning, d.rows,
                       fmt::format("{:.4g}", d.mean), fmt::format("{:.4g}", d.p10),
                       fmt::format("{:.4g}", d.median), fmt::format("{:.4g}", d.p90)));
    }
    line();
  }
  // Variance reduction (Lemma B.1): fused vs instantaneous per pair.
  bool any_variance = false;
  for (const PairStats& p : pairs) {
    double fused = kNaN, inst = kNaN;
    for (const DiagnosticRow& d : diagnostics) {
      if (d.pair != p.key || !d.mnemo) continue;
      if (d.column == "mnemo_fused_variance") fused = d.mean;
      if (d.column == "mnemo_instantaneous_variance") inst = d.mean;
    }
    if (!std::isfinite(fused) || !std::isfinite(inst) || inst <= 0.0) continue;
    if (!any_variance) {
      line("Variance of the action-gradients (Lemma B.1 predicts that fusion reduces it):");
      line();
    }
    any_variance = true;
    line(fmt::format(
        "- {} on {}: mean fused variance / mean instantaneous variance = {} ({}).",
        Label(p.algo, false), p.env, fmt::format("{:.3g}", fused / inst),
        fused < inst ? "fusion reduced the variance" : "fusion did not reduce the variance"));
  }
  if (any_variance) line();
  std::set<std::string> logged;
  for (const DiagnosticRow& d : diagnostics)
    if (d.rows > 0) logged.insert(d.column);
  auto have = [&](std::initializer_list<const char*> cols) {
    for (const char* c : cols)
      if (logged.count(c)) return true;
    return false;
  };
  line("Not in these results:");
  line();
  line(
      "- the **bias** of the fused action-gradient (the other half of Lemma B.1's trade-off): not "
      "logged by "
      "the trainer yet.");
  if (!have({"mnemo_fused_variance", "mnemo_instantaneous_variance"}))
    line(
        "- fused vs instantaneous action-gradient variance: no done Mnemo-G (DDPG/TD3 +Mnemo) cell "
        "logged it.");
  if (!have({"mnemo_beta"})) line("- the β_t distribution: no done Mnemo-G cell logged it.");
  if (!have({"mnemo_retrieval_distance"}))
    line("- retrieval distances: no done +Mnemo cell logged them.");
  if (!have({"mnemo_w2", "mnemo_kl_align_old"}))
    line("- W2/KL to the alignment: no done Mnemo-π (PPO +Mnemo) cell logged them.");
  if (!have({"mnemo_policy_entropy", "entropy"}))
    line("- the policy entropy: no done PPO cell logged it.");
  line();

  line("## Wall-clock overhead of Mnemo");
  line();
  line(
      "Mean wall seconds of the done cells (`cell.json`), +Mnemo / baseline − 1. The paper reports "
      "10–20% for Mnemo-G (DDPG/TD3) and 5–10% for Mnemo-π (PPO) on a GPU (RTX 4060) at full "
      "budgets; "
      "these runs are small networks on a CPU, where the memory's share of the time differs.");
  line();
  line("| Task | Algorithm | Baseline s | +Mnemo s | Overhead | Paper |");
  line("|---|---|---|---|---|---|");
  for (const PairStats& p : pairs)
    line(fmt::format("| {} | {} | {} | {} | {} | {} |", p.env, Label(p.algo, false),
                     F(p.base.wall, 1), F(p.twin.wall, 1),
                     std::isfinite(p.overhead) ? F(100.0 * p.overhead, 1) + "%" : "n/a",
                     IsDeterministicFamily(p.algo) ? "10–20% (Mnemo-G)" : "5–10% (Mnemo-π)"));
  line();

  std::vector<const ReportedCell*> missing;
  for (const auto& [id, c] : results.cells)
    if (!InStatistics(c)) missing.push_back(&c);
  if (!missing.empty()) {
    line("## Cells not in the statistics");
    line();
    line("| Cell | Status | Evaluations so far |");
    line("|---|---|---|");
    for (const ReportedCell* c : missing)
      line(fmt::format("| {} | {} | {} |", c->id,
                       c->status == "done" ? "done, final score not finite" : c->status,
                       c->eval_step.size()));
    line();
  }
  WriteFile(out_dir / "REPORT.md", md);
  summary.report = out_dir / "REPORT.md";
  return summary;
}

}  // namespace mnemo::experiments
