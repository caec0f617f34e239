#include "cli/oracle/conform.h"

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <optional>
#include <ostream>
#include <set>
#include <string_view>

#include "cli/common/args.h"
#include "cli/oracle/conform_cases.h"
#include "cli/oracle/conform_child.h"
#include "cli/oracle/json_io.h"
#include "cli/oracle/oracle.h"
#include "core/errors.h"

namespace mnemo::oracle {
namespace {

// ---------------------------------------------------------------------------------------------
// Comparison.

struct ConformErrors {
  double worst_rel = 0.0;  // max |x − y| / |y| over y != 0
  double worst_abs = 0.0;  // max |x − y|
};

// The first difference between a reference and a candidate answer.
struct ConformDifference {
  std::string field;   // top-level response field ("ok" for a status mismatch)
  std::string detail;  // what differs, with both values
};

std::string ConformShort(const Json& value) {
  std::string text;
  try {
    text = Serialize(value);
  } catch (const std::exception&) {
    text = value.dump();
  }
  if (text.size() > 200) text = text.substr(0, 200) + "...";
  return text;
}

class ConformComparer {
 public:
  ConformComparer(double rtol, double atol) : rtol_(rtol), atol_(atol) {}

  bool Within(double x, double y) const { return std::abs(x - y) <= atol_ + rtol_ * std::abs(y); }

  // Compares `cand` against `ref` (recursively for arrays). Returns an empty string when they
  // agree, else what differs at `path`.
  std::string Compare(const Json& ref,
                      const Json& cand,
                      bool integer,
                      const std::string& path,
                      ConformErrors& errors) const {
    if (ref.is_number()) {
      if (!cand.is_number())
        return fmt::format("{}: reference {}, candidate {} (not a number)", path, ConformShort(ref),
                           ConformShort(cand));
      const double y = ref.get<double>();
      const double x = cand.get<double>();
      if (integer) {
        if (x != y)
          return fmt::format("{}: reference {}, candidate {} (integers compared exactly)", path,
                             ConformShort(ref), ConformShort(cand));
        return {};
      }
      const double diff = std::abs(x - y);
      errors.worst_abs = std::max(errors.worst_abs, diff);
      if (y != 0.0) errors.worst_rel = std::max(errors.worst_rel, diff / std::abs(y));
      if (!Within(x, y))
        return fmt::format(
            "{}: reference {}, candidate {} (|x - y| = {:.3g} > atol + rtol |y| = "
            "{:.3g})",
            path, FormatDouble(y), FormatDouble(x), diff, atol_ + rtol_ * std::abs(y));
      return {};
    }
    if (ref.is_array()) {
      if (!cand.is_array())
        return fmt::format("{}: reference is an array of {}, candidate {}", path, ref.size(),
                           ConformShort(cand));
      if (cand.size() != ref.size())
        return fmt::format("{}: reference has {} entries, candidate {}", path, ref.size(),
                           cand.size());
      for (std::size_t i = 0; i < ref.size(); ++i) {
        std::string d = Compare(ref[i], cand[i], integer, fmt::format("{}[{}]", path, i), errors);
        if (!d.empty()) return d;
      }
      return {};
    }
    if (ref != cand)
      return fmt::format("{}: reference {}, candidate {}", path, ConformShort(ref),
                         ConformShort(cand));
    return {};
  }

  // retrieve: the indices rule. Positions may hold another item than the reference's when that
  // item's reference score is within tolerance of the reference's score at that position (a
  // near tie, broken differently by rounding). Sets `same` when the indices are identical.
  std::string CompareIndices(const Json& request,
                             const Json& ref,
                             const Json& cand,
                             bool& same) const {
    same = false;
    const Json& ri = ref["indices"];
    const auto it = cand.find("indices");
    if (it == cand.end()) return "indices: missing in the candidate's answer";
    const Json& ci = *it;
    if (!ci.is_array() || ci.size() != ri.size())
      return fmt::format("indices: reference {}, candidate {}", ConformShort(ri), ConformShort(ci));
    if (ci == ri) {
      same = true;
      return {};
    }
    // κ of every key, by the reference.
    Json similarity = request;
    similarity["op"] = "similarity";
    const Json all = Json::parse(HandleLine(Serialize(similarity)));
    if (!all.value("ok", false)) return "indices: internal: the reference similarity failed";
    const Json& scores = all["scores"];
    std::set<long long> seen;
    for (std::size_t p = 0; p < ri.size(); ++p) {
      const Json& c = ci[p];
      if (!c.is_number() || c.get<double>() != std::floor(c.get<double>()) || c.get<double>() < 0 ||
          c.get<double>() >= static_cast<double>(scores.size()))
        return fmt::format("indices[{}]: candidate {} is not a key index", p, ConformShort(c));
      const auto index = static_cast<long long>(c.get<double>());
      if (!seen.insert(index).second)
        return fmt::format("indices[{}]: candidate repeats index {}", p, index);
      const double want = ref["scores"][p].get<double>();
      const double got = scores[static_cast<std::size_t>(index)].get<double>();
      if (!Within(got, want))
        return fmt::format(
            "indices[{}]: reference {}, candidate {} (its reference score {} is "
            "not tied with {})",
            p, ConformShort(ri[p]), index, FormatDouble(got), FormatDouble(want));
    }
    return {};
  }

  std::optional<ConformDifference> CompareAnswers(std::string_view op,
                                                  const Json& request,
                                                  const Json& ref,
                                                  const Json& cand,
                                                  ConformErrors& errors) const {
    const bool ref_ok = ref.value("ok", false);
    const bool cand_ok = cand["ok"].get<bool>();
    if (ref_ok != cand_ok) {
      const auto error_of = [](const Json& answer) {
        const auto it = answer.find("error");
        return it != answer.end() && it->is_string() ? it->get<std::string>()
                                                     : std::string("(no error text)");
      };
      return ConformDifference{
          "ok", ref_ok ? fmt::format("reference ok:true, candidate ok:false ({})", error_of(cand))
                       : fmt::format("reference ok:false ({}), candidate ok:true", error_of(ref))};
    }
    if (!ref_ok) return std::nullopt;  // both refuse: the texts are not compared
    bool same_indices = true;
    if (op == "retrieve" && ref.contains("indices")) {
      std::string d = CompareIndices(request, ref, cand, same_indices);
      if (!d.empty()) return ConformDifference{"indices", d};
    }
    for (const auto& [key, value] : ref.items()) {
      if (key == "id" || key == "ok" || IsUncomparedField(op, key)) continue;
      if (op == "retrieve" && key == "indices") continue;  // compared above
      // Under a differently broken tie the neighbours differ, and so may the aggregate.
      if (op == "retrieve" && key == "aggregate" && !same_indices) continue;
      const auto it = cand.find(key);
      if (it == cand.end())
        return ConformDifference{key, fmt::format("{}: missing in the candidate's answer", key)};
      std::string d = Compare(value, *it, IsIntegerField(op, key), key, errors);
      if (!d.empty()) return ConformDifference{key, d};
    }
    return std::nullopt;
  }

 private:
  double rtol_, atol_;
};

// ---------------------------------------------------------------------------------------------
// One request to both sides.

// Answers are at most a matrix in an object (3 levels) plus the echoed id; deeper lines are
// refused before parsing, so that no recursion over a hostile answer can exhaust the stack.
constexpr int kConformMaxNesting = 64;

int ConformNestingDepth(std::string_view line) {
  int depth = 0, deepest = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (in_string) {
      if (c == '\\') {
        ++i;
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return deepest;
}

struct ConformFatal {
  int status = kConformPass;  // kConformProtocol, kConformCrash or kConformTimeout
  std::string what;
};

struct ConformEvaluation {
  Json request;  // without id
  std::string sent;
  std::string ref_line, cand_line;
  Json ref, cand;
  std::optional<ConformDifference> difference;
  std::optional<ConformFatal> fatal;
};

std::string ConformSignature(const ConformEvaluation& e) {
  return fmt::format("{}/{}/{}", e.ref.value("ok", false), e.cand["ok"].get<bool>(),
                     e.difference->field);
}

class ConformSession {
 public:
  explicit ConformSession(const ConformOptions& options)
      : options_(options),
        comparer_(options.rtol, options.atol),
        child_(options.candidate,
               CandidateLimits{options.max_line_bytes, options.max_total_bytes}) {}

  // Sends `request` (an "id" is added) and reads the answer; the reference answers in-process.
  ConformEvaluation Ask(const Json& request, ConformErrors& errors) {
    ConformEvaluation e;
    e.request = request;
    const long long id = next_id_++;
    Json with_id = Json::object();
    with_id["id"] = id;
    for (const auto& [key, value] : request.items())
      if (key != "id") with_id[key] = value;
    e.sent = Serialize(with_id);
    last_sent_ = e.sent;
    e.ref_line = HandleLine(e.sent);
    e.ref = Json::parse(e.ref_line);

    const double timeout =
        id == 0 ? std::max(options_.timeout_seconds, options_.startup_timeout_seconds)
                : options_.timeout_seconds;
    const CandidateReply reply = child_.Ask(e.sent, timeout);
    switch (reply.kind) {
      case CandidateReply::Kind::kTimeout:
        e.fatal = ConformFatal{kConformTimeout,
                               fmt::format("TIMEOUT: no answer within {:g} s (after {} answers)",
                                           options_.timeout_seconds, answers_)};
        return e;
      case CandidateReply::Kind::kExited:
        e.fatal =
            ConformFatal{kConformCrash, fmt::format("CRASH: the candidate {} after {} answers",
                                                    child_.ExitDescription(), answers_)};
        return e;
      case CandidateReply::Kind::kFlood:
        e.fatal = ConformFatal{kConformProtocol,
                               fmt::format("FLOOD: the candidate wrote {}", reply.line)};
        return e;
      case CandidateReply::Kind::kLine:
        break;
    }
    e.cand_line = reply.line;
    const auto malformed = [&](const std::string& why) {
      e.fatal = ConformFatal{kConformProtocol, fmt::format("MALFORMED answer: {}; the answer: {}",
                                                           why, e.cand_line.substr(0, 300))};
      return e;
    };
    if (ConformNestingDepth(e.cand_line) > kConformMaxNesting)
      return malformed(fmt::format("nested deeper than {} levels", kConformMaxNesting));
    try {
      e.cand = Json::parse(e.cand_line);
    } catch (const Json::exception& ex) {
      return malformed(fmt::format("not JSON ({})", ex.what()));
    }
    if (!e.cand.is_object()) return malformed("not a JSON object");
    const auto id_it = e.cand.find("id");
    if (id_it == e.cand.end()) return malformed("no id");
    if (*id_it != Json(id)) {
      if (id_it->is_number_integer() && id_it->get<long long>() < id &&
          id_it->get<long long>() >= 0) {
        e.fatal = ConformFatal{
            kConformProtocol,
            fmt::format("OUT OF ORDER: expected the answer to id {}, got one with id {} (an "
                        "earlier request's)",
                        id, id_it->get<long long>())};
        return e;
      }
      return malformed(fmt::format("wrong id: expected {}, got {}", id, ConformShort(*id_it)));
    }
    const auto ok_it = e.cand.find("ok");
    if (ok_it == e.cand.end() || !ok_it->is_boolean())
      return malformed("\"ok\" missing or not a boolean");
    ++answers_;
    if (id == 0) return e;  // the handshake is not compared
    e.difference =
        comparer_.CompareAnswers(request.value("op", ""), request, e.ref, e.cand, errors);
    return e;
  }

  const std::string& last_sent() const { return last_sent_; }
  CandidateProcess& child() { return child_; }

 private:
  const ConformOptions& options_;
  ConformComparer comparer_;
  CandidateProcess child_;
  long long next_id_ = 0;
  long long answers_ = 0;
  std::string last_sent_;
};

// ---------------------------------------------------------------------------------------------
// Shrinking.

// How simple a number reads: 0, then small integers, then decimals by their digit count.
int ConformComplexity(double x) {
  if (x == 0.0) return 0;
  const int sign = x < 0 ? 1 : 0;
  if (x == std::floor(x) && std::abs(x) < 1e15)
    return 1 + sign + static_cast<int>(std::log10(std::abs(x) + 1.0));
  for (int digits = 1; digits <= 17; ++digits) {
    const double y = std::strtod(fmt::format("{:.{}g}", x, digits).c_str(), nullptr);
    if (y == x) return 20 + sign + digits;
  }
  return 40;
}

// Every numeric leaf of the request (paths into top-level fields and their arrays).
void ConformNumberPaths(const Json& value,
                        const Json::json_pointer& at,
                        std::vector<Json::json_pointer>& out) {
  if (value.is_number()) {
    out.push_back(at);
  } else if (value.is_array()) {
    for (std::size_t i = 0; i < value.size(); ++i) ConformNumberPaths(value[i], at / i, out);
  }
}

std::vector<Json> ShrinkCandidates(std::string_view op, const Json& request) {
  std::vector<Json> out;
  // 1. Fewer rows / entries / dimensions, consistently across the op's related fields.
  for (const auto& group : ShapeGroups(op)) {
    const long size = GroupSize(request, group);
    for (long j = 0; j < size; ++j) out.push_back(RemoveGroupEntry(request, group, j));
  }
  // 2. Fewer fields (defaults instead).
  for (const auto& [key, value] : request.items())
    if (key != "op") {
      Json smaller = request;
      smaller.erase(key);
      out.push_back(std::move(smaller));
    }
  // 3. Simpler numbers: 0, 1, −1, an integer, fewer digits.
  std::vector<Json::json_pointer> paths;
  for (const auto& [key, value] : request.items())
    if (key != "op") ConformNumberPaths(value, Json::json_pointer("/" + key), paths);
  for (const auto& path : paths) {
    const double x = request[path].get<double>();
    const int complexity = ConformComplexity(x);
    std::vector<double> simpler = {0.0, 1.0, -1.0, 2.0, -2.0, std::trunc(x), std::round(x)};
    for (int digits = 1; digits <= 4; ++digits)
      simpler.push_back(std::strtod(fmt::format("{:.{}g}", x, digits).c_str(), nullptr));
    std::set<double> tried;
    for (double y : simpler) {
      if (!(ConformComplexity(y) < complexity) || !tried.insert(y).second) continue;
      Json smaller = request;
      smaller[path] = y;
      out.push_back(std::move(smaller));
    }
  }
  return out;
}

struct ConformShrunk {
  ConformEvaluation best;
  int steps = 0;
  int requests = 0;
  std::optional<ConformFatal> fatal;  // the candidate failed while shrinking
};

ConformShrunk Shrink(ConformSession& session,
                     std::string_view op,
                     const ConformEvaluation& failing,
                     int budget,
                     ConformErrors& errors) {
  ConformShrunk s{failing, 0, 0, std::nullopt};
  const std::string signature = ConformSignature(failing);
  bool progress = true;
  while (progress && s.requests < budget) {
    progress = false;
    for (const Json& candidate : ShrinkCandidates(op, s.best.request)) {
      if (s.requests >= budget) break;
      ++s.requests;
      ConformEvaluation e = session.Ask(candidate, errors);
      if (e.fatal) {
        s.fatal = e.fatal;
        return s;
      }
      if (e.difference && ConformSignature(e) == signature) {
        s.best = std::move(e);
        ++s.steps;
        progress = true;
        break;
      }
    }
  }
  return s;
}

// ---------------------------------------------------------------------------------------------
// The run.

struct ConformOpStats {
  std::string op;
  int cases = 0, passes = 0, both_refused = 0, mismatches = 0;
  ConformErrors errors;
};

void PrintTable(const std::vector<ConformOpStats>& stats, std::ostream& report) {
  report << fmt::format("{:<21} {:>6} {:>6} {:>8} {:>10} {:>13} {:>13}\n", "op", "cases", "passes",
                        "refused", "mismatches", "worst rel err", "worst abs err");
  for (const ConformOpStats& s : stats)
    report << fmt::format("{:<21} {:>6} {:>6} {:>8} {:>10} {:>13.3g} {:>13.3g}\n", s.op, s.cases,
                          s.passes, s.both_refused, s.mismatches, s.errors.worst_rel,
                          s.errors.worst_abs);
}

int ReportFatal(const ConformFatal& fatal,
                const ConformSession& session,
                const std::vector<ConformOpStats>& stats,
                std::ostream& report) {
  report << fatal.what << "\n  last request sent: " << session.last_sent() << "\n";
  PrintTable(stats, report);
  report << "result: FAIL (" << fatal.what.substr(0, fatal.what.find(':')) << ")\n";
  report.flush();
  return fatal.status;
}

int Run(const ConformOptions& options, std::ostream& report) {
  options.Validate();
  const std::vector<std::string> known = ConformOps();
  for (const std::string& op : options.ops)
    if (std::find(known.begin(), known.end(), op) == known.end())
      ThrowInvalid("--ops", fmt::format("unknown op {}; the harness checks: {}", QuoteString(op),
                                        fmt::join(known, ", ")));

  IgnoreSigpipe ignore_sigpipe;
  ConformSession session(options);
  std::vector<ConformOpStats> stats;
  ConformErrors handshake_errors;

  // The handshake: which ops does the candidate claim?
  Json ops_request = Json::object();
  ops_request["op"] = "ops";
  ConformEvaluation hello = session.Ask(ops_request, handshake_errors);
  if (hello.fatal) return ReportFatal(*hello.fatal, session, stats, report);
  const auto ops_it = hello.cand.find("ops");
  if (!hello.cand["ok"].get<bool>() || ops_it == hello.cand.end() || !ops_it->is_array())
    return ReportFatal({kConformProtocol,
                        "MALFORMED answer to {\"op\":\"ops\"}: no \"ops\" "
                        "array; the answer: " +
                            hello.cand_line.substr(0, 300)},
                       session, stats, report);
  std::vector<std::string> claimed;
  for (const Json& name : *ops_it)
    if (name.is_string()) claimed.push_back(name.get<std::string>());
  report << fmt::format(
      "candidate: {}\n  protocol {}, claims {} ops: {}\n", options.candidate,
      hello.cand.contains("version") ? ConformShort(hello.cand["version"]) : "(no version)",
      claimed.size(), fmt::join(claimed, ", "));

  std::vector<std::string> selected;
  if (options.ops.empty()) {
    for (const std::string& op : known)
      if (std::find(claimed.begin(), claimed.end(), op) != claimed.end()) selected.push_back(op);
  } else {
    for (const std::string& op : options.ops) {
      if (std::find(claimed.begin(), claimed.end(), op) == claimed.end()) {
        report << fmt::format("--ops: the candidate does not claim {} (it claims: {})\n",
                              QuoteString(op), fmt::join(claimed, ", "));
        session.child().Finish();
        return kConformUsage;
      }
      if (std::find(selected.begin(), selected.end(), op) == selected.end()) selected.push_back(op);
    }
  }
  if (selected.empty()) {
    report << "result: FAIL (the candidate claims no op the harness checks)\n";
    session.child().Finish();
    return kConformProtocol;
  }
  report << fmt::format(
      "checking {} (seed {}; edge cases + {} random cases per op; rtol {:g}, atol {:g}; timeout "
      "{:g} s per answer)\n",
      fmt::join(selected, ", "), options.seed, options.cases, options.rtol, options.atol,
      options.timeout_seconds);

  int mismatching_ops = 0;
  for (const std::string& op : selected) {
    ConformOpStats s;
    s.op = op;
    const auto op_index =
        static_cast<std::uint64_t>(std::find(known.begin(), known.end(), op) - known.begin());
    Rng rng(options.seed * 0x9E3779B97F4A7C15ull + op_index + 1);
    std::vector<Json> cases = EdgeCases(op);
    for (int i = 0; i < options.cases; ++i) cases.push_back(RandomCase(op, rng));
    for (std::size_t c = 0; c < cases.size(); ++c) {
      ConformEvaluation e = session.Ask(cases[c], s.errors);
      if (e.fatal) {
        stats.push_back(s);
        return ReportFatal(*e.fatal, session, stats, report);
      }
      ++s.cases;
      if (!e.difference) {
        ++s.passes;
        if (!e.ref.value("ok", false)) ++s.both_refused;
        continue;
      }
      ++s.mismatches;
      if (s.mismatches > 1) {
        if (s.mismatches <= 4)
          report << fmt::format("mismatch {}, case {}: {}\n", op, c, e.difference->detail);
        continue;
      }
      report << fmt::format("MISMATCH {}, case {}: {}\n  request:   {}\n", op, c,
                            e.difference->detail, e.sent);
      ConformErrors shrink_errors;  // shrink probes are not cases
      const ConformShrunk shrunk = Shrink(session, op, e, options.shrink_budget, shrink_errors);
      report << fmt::format(
          "  shrunk in {} steps ({} requests) to\n  request:   {}\n  reference: {}\n  "
          "candidate: {}\n  difference: {}\n",
          shrunk.steps, shrunk.requests, shrunk.best.request.dump(), shrunk.best.ref_line,
          shrunk.best.cand_line, shrunk.best.difference->detail);
      if (shrunk.fatal) {
        stats.push_back(s);
        return ReportFatal(*shrunk.fatal, session, stats, report);
      }
    }
    if (s.mismatches > 0) ++mismatching_ops;
    stats.push_back(s);
  }
  session.child().Finish();
  PrintTable(stats, report);
  if (mismatching_ops > 0) {
    std::vector<std::string> names;
    for (const ConformOpStats& s : stats)
      if (s.mismatches > 0) names.push_back(s.op);
    report << fmt::format("result: FAIL (mismatches in {})\n", fmt::join(names, ", "));
    return kConformMismatch;
  }
  report << "result: PASS\n";
  return kConformPass;
}

}  // namespace

void ConformOptions::Validate() const {
  if (candidate.empty()) ThrowInvalid("--candidate", "must not be empty");
  if (cases < 0) ThrowInvalid("--cases", fmt::format("must be >= 0 (got {})", cases));
  if (!(std::isfinite(rtol) && rtol >= 0))
    ThrowInvalid("--rtol", fmt::format("must be finite and >= 0 (got {})", FormatNumber(rtol)));
  if (!(std::isfinite(atol) && atol >= 0))
    ThrowInvalid("--atol", fmt::format("must be finite and >= 0 (got {})", FormatNumber(atol)));
  if (!(std::isfinite(timeout_seconds) && timeout_seconds > 0 && timeout_seconds <= 86400))
    ThrowInvalid("--timeout", fmt::format("must be in (0, 86400] seconds (got {})",
                                          FormatNumber(timeout_seconds)));
  if (max_line_bytes < 2)
    ThrowInvalid("--max-line-bytes", fmt::format("must be >= 2 (got {})", max_line_bytes));
  if (max_total_bytes < max_line_bytes)
    ThrowInvalid("--max-total-bytes", fmt::format("must be >= --max-line-bytes ({}) (got {})",
                                                  max_line_bytes, max_total_bytes));
  if (!(std::isfinite(startup_timeout_seconds) && startup_timeout_seconds > 0 &&
        startup_timeout_seconds <= 86400))
    ThrowInvalid("--startup-timeout", fmt::format("must be in (0, 86400] seconds (got {})",
                                                  FormatNumber(startup_timeout_seconds)));
  if (shrink_budget < 0)
    ThrowInvalid("--shrink-budget", fmt::format("must be >= 0 (got {})", shrink_budget));
}

int RunConform(const ConformOptions& options, std::ostream& report) {
  return Run(options, report);
}

void AddConformCommand(CLI::App& oracle) {
  auto options = std::make_shared<ConformOptions>();
  CLI::App* conform = oracle.add_subcommand(
      "conform",
      "Check a candidate implementation of the oracle protocol against the reference "
      "(docs/oracle-conformance.md)");
  conform->footer(
      "Exit status: 0 every answer agrees; 1 a mismatch (shrunk and printed); 2 bad options; 3 a "
      "malformed, wrong-id or out-of-order answer, or output flooding; 4 the candidate crashed; "
      "5 no answer within --timeout. docs/oracle-conformance.md");
  conform
      ->add_option("--candidate", options->candidate,
                   "The candidate, a shell command (/bin/sh -c) that speaks the oracle's JSON "
                   "Lines on stdin/stdout")
      ->required();
  conform
      ->add_option("--ops", options->ops,
                   "Comma-separated ops to check (default: every op the candidate claims)")
      ->delimiter(',');
  conform->add_option("--cases", options->cases, "Random cases per op, after its edge cases")
      ->capture_default_str();
  cli::AddSeedOption(*conform, &options->seed, "Seed of the random cases");
  conform->add_option("--rtol", options->rtol, "Relative tolerance: |x - y| <= atol + rtol |y|")
      ->capture_default_str();
  conform->add_option("--atol", options->atol, "Absolute tolerance")->capture_default_str();
  conform
      ->add_option("--timeout", options->timeout_seconds,
                   "Seconds allowed for each answer (then the candidate is killed)")
      ->capture_default_str();
  conform
      ->add_option("--startup-timeout", options->startup_timeout_seconds,
                   "Seconds allowed for the first answer (the ops handshake, start-up included)")
      ->capture_default_str();
  conform
      ->add_option("--max-line-bytes", options->max_line_bytes,
                   "Cap on one answer line (output flooding)")
      ->capture_default_str();
  conform
      ->add_option("--max-total-bytes", options->max_total_bytes,
                   "Cap on everything the candidate writes")
      ->capture_default_str();
  conform
      ->add_option("--shrink-budget", options->shrink_budget,
                   "Requests the shrinker may send per mismatch")
      ->capture_default_str();
  conform->callback([options] {
    int status = kConformPass;
    try {
      status = RunConform(*options, std::cout);
    } catch (const InvalidArgument& e) {
      cli::Fail(fmt::format("mnemo oracle conform: {}", e.what()), cli::kExitUsage);
    } catch (const SimulationError& e) {
      cli::Fail(fmt::format("mnemo oracle conform: {}", e.what()), cli::kExitFailure);
    }
    std::cout.flush();
    if (status != kConformPass) throw CLI::RuntimeError(status);
  });
}

}  // namespace mnemo::oracle
