// The oracle's limits (docs/oracle.md, "Limits") and its fast request path (issue 12).
//
// Limits: every size cap answers ok:false with a message naming the field, the size and the
// limit; a line longer than the cap is refused while it is read (in-process with a small cap, and
// through the binary with the real one, whose memory must stay far below the line's size); the
// stream goes on after each refusal.
//
// Fast path: the hand-written reader gives exactly what nlohmann's parser gives (types, values bit
// for bit, key order, duplicate keys) or gives the line up; the serializer writes every double as
// printf's "%.17g" (negative zero "-0.0") and everything else as nlohmann's dump() does.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "cli/oracle/json_io.h"
#include "cli/oracle/oracle.h"
#include "core/errors.h"
#include "core/rng.h"
#include "tests/cli/run_binary.h"

namespace mnemo::oracle {
namespace {

// The answers of RunOracle to `input`, one string per line.
std::vector<std::string> LimitsRun(const std::string& input, std::size_t max_line_bytes) {
  std::istringstream in(input);
  std::ostringstream out;
  EXPECT_TRUE(RunOracle(in, out, Backend::kReference, {.max_line_bytes = max_line_bytes}));
  std::vector<std::string> lines;
  std::istringstream answers(out.str());
  for (std::string line; std::getline(answers, line);) lines.push_back(line);
  return lines;
}

// A valid request, padded with spaces inside the object to exactly `bytes` bytes.
std::string LimitsPaddedRequest(std::size_t bytes) {
  const std::string head = R"({"id":5,"op":"gaussian_w2","mean_a":[0],"std_a":[1],)";
  const std::string tail = R"("mean_b":[1],"std_b":[1]})";
  EXPECT_GE(bytes, head.size() + tail.size());
  return head + std::string(bytes - head.size() - tail.size(), ' ') + tail;
}

std::string LimitsError(const std::string& line) {
  const Json response = Json::parse(line);
  EXPECT_FALSE(response.at("ok").get<bool>()) << line;
  return response.value("error", "");
}

// n copies of `item` joined by commas.
std::string LimitsRepeat(const std::string& item, std::size_t n) {
  std::string text;
  text.reserve((item.size() + 1) * n);
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0) text += ',';
    text += item;
  }
  return text;
}

TEST(OracleLimits, LineOverTheCapIsRefusedAndTheStreamGoesOn) {
  const std::size_t cap = 100;
  const std::string ok = LimitsPaddedRequest(cap);
  const std::string over = LimitsPaddedRequest(cap + 1);
  // Exactly the cap (also with a CRLF end) is read; one byte more is not.
  const auto answers = LimitsRun(ok + "\n" + ok + "\r\n" + over + "\n" + ok + "\n", cap);
  ASSERT_EQ(answers.size(), 4u);
  for (const int i : {0, 1, 3}) {
    const Json response = Json::parse(answers[static_cast<std::size_t>(i)]);
    EXPECT_TRUE(response.at("ok").get<bool>()) << answers[static_cast<std::size_t>(i)];
    EXPECT_EQ(response.at("id"), 5);
    EXPECT_EQ(response.at("w2_squared").get<double>(), 1.0);
  }
  EXPECT_EQ(answers[2],
            "{\"id\":null,\"ok\":false,\"error\":\"request: the line has 101 bytes, more than "
            "the limit 100 (not read)\"}");
}

TEST(OracleLimits, OverlongLineIsCountedAcrossReadsUpToItsNewline) {
  // Longer than one read chunk (64 KiB), newlines inside neither; the last line has no newline.
  const std::string big(200'000, 'x');
  const auto answers = LimitsRun(big + "\n" + LimitsPaddedRequest(80) + "\n" + big + "yz", 1000);
  ASSERT_EQ(answers.size(), 3u);
  EXPECT_EQ(LimitsError(answers[0]),
            "request: the line has 200000 bytes, more than the limit 1000 (not read)");
  EXPECT_TRUE(Json::parse(answers[1]).at("ok").get<bool>());
  EXPECT_EQ(LimitsError(answers[2]),
            "request: the line has 200002 bytes, more than the limit 1000 (not read)");
}

TEST(OracleLimits, StreamOptionsAreValidated) {
  std::istringstream in("{}\n");
  std::ostringstream out;
  try {
    RunOracle(in, out, Backend::kReference, {.max_line_bytes = 0});
    FAIL() << "max_line_bytes = 0 accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("max_line_bytes"), std::string::npos) << e.what();
  }
  EXPECT_EQ(StreamOptions{}.max_line_bytes, kMaxLineBytes);
}

TEST(OracleLimits, VectorLongerThanTheLimitNamesTheField) {
  const std::string line =
      fmt::format(R"({{"id":1,"op":"gaussian_w2","mean_a":[{}],"std_a":[1],"mean_b":[0],)"
                  R"("std_b":[1]}})",
                  LimitsRepeat("0", kMaxVectorEntries + 1));
  EXPECT_EQ(LimitsError(HandleLine(line)),
            fmt::format("mean_a: has {} entries, more than the limit {}", kMaxVectorEntries + 1,
                        kMaxVectorEntries));
  EXPECT_THROW(RequireEntriesAtMost(20'000'000, 10'000'000, "keys"), InvalidArgument);
  try {
    RequireEntriesAtMost(20'000'000, 10'000'000, "keys");
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "keys: has 20000000 entries, more than the limit 10000000");
  }
  EXPECT_NO_THROW(RequireEntriesAtMost(10'000'000, 10'000'000, "keys"));
}

TEST(OracleLimits, MatrixWithMoreEntriesThanTheLimitNamesTheField) {
  const std::size_t cols = kMaxMatrixEntries / 2 + 1;
  const std::string row = "[" + LimitsRepeat("1", cols) + "]";
  const std::string line = fmt::format(
      R"({{"id":1,"op":"gaussian_barycenter","means":[{},{}],"stds":[[1]],"weights":[1]}})", row,
      row);
  EXPECT_EQ(LimitsError(HandleLine(line)),
            fmt::format("means: has {} entries (2 rows of {}), more than the limit {}", 2 * cols,
                        cols, kMaxMatrixEntries));
}

TEST(OracleLimits, TooManyArraysOrObjectsOrMembersAreRefusedBeforeParsing) {
  const std::string arrays = "[" + LimitsRepeat("[]", kMaxLineContainers) + "]";
  EXPECT_EQ(LimitsError(HandleLine(R"({"id":1,"op":"ops","x":)" + arrays + "}")),
            fmt::format("request: has more than {} arrays and objects, the limit per line",
                        kMaxLineContainers));
  // One container fewer is read (and the unknown field ignored).
  const std::string fewer = "[" + LimitsRepeat("[]", kMaxLineContainers - 3) + "]";
  EXPECT_TRUE(
      Json::parse(HandleLine(R"({"id":1,"op":"ops","x":)" + fewer + "}")).at("ok").get<bool>());

  std::string members;
  for (std::size_t i = 0; i <= kMaxObjectMembers; ++i)
    members += fmt::format("{}\"k{}\":0", i > 0 ? "," : "", i);
  EXPECT_EQ(
      LimitsError(HandleLine(R"({"op":"ops","id":{)" + members + "}}")),
      fmt::format("request: an object has more than {} members, the limit", kMaxObjectMembers));
  // Exactly the limit is read; the id is echoed whole.
  const std::string at_limit = members.substr(0, members.rfind(','));
  const Json response = Json::parse(HandleLine(R"({"op":"ops","id":{)" + at_limit + "}}"));
  EXPECT_TRUE(response.at("ok").get<bool>());
  EXPECT_EQ(response.at("id").size(), kMaxObjectMembers);
}

TEST(OracleLimits, SinkhornSizesIterationsAndWorkAreCapped) {
  const auto uniform = [](std::size_t n) {
    return "[" + LimitsRepeat(FormatDouble(1.0 / static_cast<double>(n)), n) + "]";
  };
  EXPECT_EQ(LimitsError(HandleLine(fmt::format(R"({{"op":"sinkhorn","a":{},"b":{},"cost":[]}})",
                                               uniform(2001), uniform(2000)))),
            "cost: the plan would have 4002000 entries (2001 x 2000), more than the limit 4000000");
  EXPECT_EQ(LimitsError(
                HandleLine(R"({"op":"sinkhorn","a":[1],"b":[1],"cost":[[0]],"max_iter":1000001})")),
            "max_iter: must be at most 1000000, the limit (got 1000001)");
  EXPECT_EQ(LimitsError(HandleLine(
                fmt::format(R"({{"op":"sinkhorn","a":{},"b":{},"cost":[],"max_iter":1000000}})",
                            uniform(101), uniform(100)))),
            "max_iter: 1000000 sweeps of a 101 x 100 plan are 10100000000 entry updates, more "
            "than the limit 10000000000");
  EXPECT_EQ(LimitsError(HandleLine(fmt::format(R"({{"op":"categorical_fuse","p":{},"p_hist":{}}})",
                                               uniform(2001), uniform(2001)))),
            "p: the plan would have 4004001 entries (2001 x 2001), more than the limit 4000000");
  const std::string samples = "[" + LimitsRepeat("[0.5]", 2001) + "]";
  EXPECT_EQ(
      LimitsError(HandleLine(fmt::format(
          R"({{"op":"gaussian_sample_fuse","samples_a":{},"samples_b":{}}})", samples, samples))),
      "samples_a: the plan would have 4004001 entries (2001 x 2001), more than the limit 4000000");
  // Just within: a 2000 x 2000 plan at 2500 sweeps is exactly the work limit (not run here: the
  // marginals are not a valid pair, which is the next check).
  EXPECT_EQ(LimitsError(HandleLine(
                fmt::format(R"({{"op":"sinkhorn","a":{},"b":{},"cost":[],"max_iter":2500}})",
                            uniform(2000), uniform(2000)))),
            "cost: has 0 rows, expected 2000 (the size of a)");
}

TEST(OracleLimits, AttentionWorkIsCapped) {
  // 200000 keys × (100000 × 1) w_key = 2e10 products.
  const std::string keys = "[" + LimitsRepeat("[1]", 200'000) + "]";
  const std::string w = "[" + LimitsRepeat("[1]", 100'000) + "]";
  EXPECT_EQ(LimitsError(HandleLine(fmt::format(
                R"({{"op":"similarity","kernel":"attention","query":[1],"keys":{},"w_query":{},)"
                R"("w_key":{}}})",
                keys, w, w))),
            "keys: 200000 keys through a 100000 x 1 w_key are 20000000000 products, more than "
            "the limit 10000000000");
}

// ---------------------------------------------------------------------------------------------
// Through the binary: the real cap, and the memory the process takes for a line beyond it.

struct LimitsChild {
  int exit_code = -1;
  long max_rss_kib = 0;
  std::string out;
};

// `mnemo oracle` with stdin from `input` and stdout to `output`, waited for with its rusage.
LimitsChild LimitsRunMnemo(const std::string& input, const std::string& output) {
  LimitsChild child;
  const std::string exe = clitest::MnemoBinary();
  const pid_t pid = fork();
  if (pid == 0) {
    const int in = open(input.c_str(), O_RDONLY);
    const int out = open(output.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (in < 0 || out < 0) _exit(126);
    dup2(in, STDIN_FILENO);
    dup2(out, STDOUT_FILENO);
    // Under ASan, freed buffers stay in its quarantine (to catch uses after free), so the peak
    // RSS would count every buffer the line reader ever outgrew; without the quarantine it
    // measures what the program holds. Other builds ignore ASAN_OPTIONS.
    const char* asan = std::getenv("ASAN_OPTIONS");
    const std::string options = std::string(asan != nullptr ? asan : "") +
                                (asan != nullptr ? ":" : "") + "quarantine_size_mb=0";
    setenv("ASAN_OPTIONS", options.c_str(), 1);
    execl(exe.c_str(), exe.c_str(), "oracle", static_cast<char*>(nullptr));
    _exit(127);
  }
  if (pid < 0) return child;
  int status = 0;
  rusage usage{};
  while (wait4(pid, &status, 0, &usage) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status)) child.exit_code = WEXITSTATUS(status);
  child.max_rss_kib = usage.ru_maxrss;
  child.out = clitest::ReadFile(output);
  return child;
}

// Writes `bytes` bytes of 'x' to `file` in pieces (the test never holds the line itself).
void LimitsWriteFiller(std::ofstream& file, std::size_t bytes) {
  const std::string piece(1 << 20, 'x');
  for (std::size_t left = bytes; left > 0;) {
    const std::size_t n = std::min(left, piece.size());
    file.write(piece.data(), static_cast<std::streamsize>(n));
    left -= n;
  }
}

TEST(OracleLimitsBinary, LinesBeyondTheCapAreRefusedInBoundedMemory) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  clitest::TempDir dir("oracle-limits");
  const std::string request = LimitsPaddedRequest(80);
  {
    std::ofstream small(dir / "small.jsonl");
    small << request << "\n";
  }
  // A line of cap + 1 bytes, a request, a line of 4 caps, a request.
  const std::size_t huge = 4 * kMaxLineBytes;
  {
    std::ofstream file(dir / "big.jsonl", std::ios::binary);
    LimitsWriteFiller(file, kMaxLineBytes + 1);
    file << "\n" << request << "\n";
    LimitsWriteFiller(file, huge);
    file << "\n" << request << "\n";
  }
  const LimitsChild baseline = LimitsRunMnemo(dir / "small.jsonl", dir / "small.out");
  const LimitsChild big = LimitsRunMnemo(dir / "big.jsonl", dir / "big.out");
  ASSERT_EQ(baseline.exit_code, 0);
  ASSERT_EQ(big.exit_code, 0) << big.out.substr(0, 1000);
  std::istringstream answers(big.out);
  std::vector<std::string> lines;
  for (std::string line; std::getline(answers, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), 4u) << big.out.substr(0, 1000);
  EXPECT_EQ(LimitsError(lines[0]),
            fmt::format("request: the line has {} bytes, more than the limit {} (not read)",
                        kMaxLineBytes + 1, kMaxLineBytes));
  EXPECT_EQ(LimitsError(lines[2]),
            fmt::format("request: the line has {} bytes, more than the limit {} (not read)", huge,
                        kMaxLineBytes));
  for (const std::size_t i : {1u, 3u}) {
    EXPECT_EQ(lines[i], baseline.out.substr(0, baseline.out.size() - 1));
    EXPECT_TRUE(Json::parse(lines[i]).at("ok").get<bool>()) << lines[i];
  }
  // At most one cap is ever held (plus a read chunk and the buffers the line outgrew on its way
  // to one cap); holding the 4-cap line whole would take 4 caps: the peak must stay within 3
  // caps of the baseline run's (under ASan with its quarantine off, see LimitsRunMnemo).
  const long limit_kib = baseline.max_rss_kib + static_cast<long>(3 * kMaxLineBytes / 1024);
  EXPECT_LT(big.max_rss_kib, limit_kib)
      << "baseline " << baseline.max_rss_kib << " KiB, line of " << huge / 1024 << " KiB";
}

// ---------------------------------------------------------------------------------------------
// The fast reader against nlohmann's parser.

// Same type at every node, same key order, floats bit for bit.
void LimitsExpectIdentical(const Json& a, const Json& b, const std::string& where) {
  ASSERT_EQ(static_cast<int>(a.type()), static_cast<int>(b.type())) << where;
  switch (a.type()) {
    case Json::value_t::array:
      ASSERT_EQ(a.size(), b.size()) << where;
      for (std::size_t i = 0; i < a.size(); ++i)
        LimitsExpectIdentical(a[i], b[i], fmt::format("{}[{}]", where, i));
      return;
    case Json::value_t::object: {
      ASSERT_EQ(a.size(), b.size()) << where;
      auto ib = b.items().begin();
      for (const auto& [key, value] : a.items()) {
        ASSERT_EQ(key, ib.key()) << where;
        LimitsExpectIdentical(value, ib.value(), where + "." + key);
        ++ib;
      }
      return;
    }
    case Json::value_t::number_float: {
      const double x = a.get<double>();
      const double y = b.get<double>();
      std::uint64_t bx = 0;
      std::uint64_t by = 0;
      std::memcpy(&bx, &x, sizeof x);
      std::memcpy(&by, &y, sizeof y);
      EXPECT_EQ(bx, by) << where << ": " << FormatDouble(x) << " vs " << FormatDouble(y);
      return;
    }
    default:
      EXPECT_EQ(a, b) << where;
  }
}

// A number literal of many spellings: integers of every width (beyond 64 bits too), -0,
// fractions, exponents, subnormals, underflow and overflow.
std::string LimitsNumberText(Rng& rng) {
  static const char* const kFixed[] = {"0",
                                       "-0",
                                       "0.0",
                                       "-0.0",
                                       "1e5",
                                       "1E+5",
                                       "1e-5",
                                       "4.9e-324",
                                       "2.2250738585072014e-308",
                                       "2.2250738585072011e-308",
                                       "1e-400",
                                       "-1e-400",
                                       "0e999",
                                       "1.7976931348623157e308",
                                       "1.7976931348623159e308",
                                       "1e999",
                                       "18446744073709551615",
                                       "18446744073709551616",
                                       "-9223372036854775808",
                                       "-9223372036854775809",
                                       "123456789012345678901234567890",
                                       "0.1000000000000000055511151231257827",
                                       "9007199254740993",
                                       "01",
                                       "1.",
                                       ".5",
                                       "-",
                                       "+1",
                                       "1e",
                                       "0x10"};
  switch (rng.Below(4)) {
    case 0:
      return kFixed[rng.Below(std::size(kFixed))];
    case 1:
      return fmt::format("{}", static_cast<std::int64_t>(rng.Next() >> rng.Below(64)) *
                                   (rng.Below(2) == 0 ? 1 : -1));
    case 2: {
      // Any finite double, in %.{p}g for a random precision.
      double x = 0.0;
      do {
        const std::uint64_t bits = rng.Next();
        std::memcpy(&x, &bits, sizeof x);
      } while (!std::isfinite(x));
      char text[64];
      std::snprintf(text, sizeof text, "%.*g", static_cast<int>(1 + rng.Below(20)), x);
      return text;
    }
    default:
      return fmt::format("{}e{}", rng.Uniform(-10, 10), static_cast<int>(rng.Below(40)) - 20);
  }
}

std::string LimitsStringText(Rng& rng) {
  static const char* const kFixed[] = {
      "\"\"",        "\"op\"",       "\"a b\"",  "\"\\n\"",  "\"\\u00e9\"", "\"\xc3\xa9\"",
      "\"\\ud800\"", "\"\\\"\\\\\"", "\"\x7f\"", "\"\x01\"", "\"\xff\"",    "\"unterminated"};
  return kFixed[rng.Below(std::size(kFixed))];
}

std::string LimitsValueText(Rng& rng, int depth) {
  const auto space = [&] {
    return rng.Below(4) == 0 ? std::string(" \t\r\n").substr(rng.Below(4), 1) : "";
  };
  switch (depth > 3 ? rng.Below(3) : rng.Below(5)) {
    case 0:
      return LimitsNumberText(rng);
    case 1: {
      static const char* const kWords[] = {"true", "false", "null", "nul"};
      return rng.Below(3) == 0 ? LimitsStringText(rng) : kWords[rng.Below(std::size(kWords))];
    }
    case 2:
      return LimitsNumberText(rng);
    case 3: {
      std::string text = "[" + space();
      const auto n = rng.Below(5);
      for (std::uint64_t i = 0; i < n; ++i)
        text += (i > 0 ? "," + space() : "") + LimitsValueText(rng, depth + 1) + space();
      return text + "]";
    }
    default: {
      std::string text = "{" + space();
      const auto n = rng.Below(5);
      for (std::uint64_t i = 0; i < n; ++i) {
        const std::string key =
            rng.Below(6) == 0 ? LimitsStringText(rng) : fmt::format("\"k{}\"", rng.Below(3));
        text += (i > 0 ? "," + space() : "") + key + space() + ":" + space() +
                LimitsValueText(rng, depth + 1);
      }
      return text + space() + "}";
    }
  }
}

TEST(OracleFastReader, GivesWhatNlohmannGivesOrGivesUp) {
  Rng rng(20261221);
  int taken = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    std::string text = LimitsValueText(rng, 0);
    if (rng.Below(10) == 0) text = text.substr(0, rng.Below(text.size() + 1));  // truncated
    Json fast;
    const bool read = ParseJsonFast(text, fast);
    Json slow;
    bool parsed = true;
    try {
      slow = Json::parse(text);
    } catch (const Json::exception&) {
      parsed = false;
    }
    if (!read) continue;
    ++taken;
    ASSERT_TRUE(parsed) << "the fast reader took a line nlohmann refuses: " << text;
    LimitsExpectIdentical(fast, slow, text);
    if (HasFailure()) return;
  }
  // Most of the lines are taken (the rest hold escapes, bad literals, ...).
  EXPECT_GT(taken, 5000);
}

TEST(OracleFastReader, TakesTheExampleRequests) {
  std::ifstream file(std::string(MNEMO_SOURCE_DIR) + "/examples/oracle_requests.jsonl");
  int lines = 0;
  for (std::string line; std::getline(file, line); ++lines) {
    Json fast;
    const bool read = ParseJsonFast(line, fast);
    if (line.find("bad-6") != std::string::npos) {  // the one truncated line
      EXPECT_FALSE(read);
      continue;
    }
    ASSERT_TRUE(read) << line;
    LimitsExpectIdentical(fast, Json::parse(line), line);
  }
  EXPECT_GT(lines, 15);
}

// ---------------------------------------------------------------------------------------------
// The serializer against the contract.

// The contract's text of a value: doubles "%.17g" (negative zero "-0.0"), the rest nlohmann's.
std::string LimitsContractText(const Json& value) {
  switch (value.type()) {
    case Json::value_t::number_float: {
      const double x = value.get<double>();
      if (x == 0.0 && std::signbit(x)) return "-0.0";
      char text[64];
      std::snprintf(text, sizeof text, "%.17g", x);
      return text;
    }
    case Json::value_t::array: {
      std::string text = "[";
      for (std::size_t i = 0; i < value.size(); ++i)
        text += (i > 0 ? "," : "") + LimitsContractText(value[i]);
      return text + "]";
    }
    case Json::value_t::object: {
      std::string text = "{";
      bool first = true;
      for (const auto& [key, item] : value.items()) {
        text += (first ? "" : ",") + Json(key).dump() + ":" + LimitsContractText(item);
        first = false;
      }
      return text + "}";
    }
    default:
      return value.dump();
  }
}

TEST(OracleFastSerializer, PrintsEveryDoubleAsPrintf17g) {
  Rng rng(7);
  for (int trial = 0; trial < 100000; ++trial) {
    double x = 0.0;
    const std::uint64_t bits = rng.Next();
    std::memcpy(&x, &bits, sizeof x);
    if (trial % 3 == 0) x = rng.Uniform(-1000, 1000);
    if (!std::isfinite(x)) continue;
    char text[64];
    std::snprintf(text, sizeof text, "%.17g", x);
    const std::string expected = x == 0.0 && std::signbit(x) ? "-0.0" : text;
    ASSERT_EQ(FormatDouble(x), expected);
  }
}

TEST(OracleFastSerializer, AnswersAreTheContractsTextOfTheirValues) {
  // Responses of every kind (results, echoed ids of every type, errors with escaped text) are
  // reparsed and written again by the contract's rules: the same bytes.
  Rng rng(11);
  std::ifstream file(std::string(MNEMO_SOURCE_DIR) + "/examples/oracle_requests.jsonl");
  std::vector<std::string> lines;
  for (std::string line; std::getline(file, line);) lines.push_back(line);
  for (int trial = 0; trial < 300; ++trial) {
    std::string id = LimitsValueText(rng, 2);
    lines.push_back(fmt::format(
        R"({{"id":{},"op":"gaussian_w2","mean_a":[{}],"std_a":[1],"mean_b":[{}],"std_b":[2]}})", id,
        FormatDouble(rng.Uniform(-3, 3)), FormatDouble(rng.Uniform(-3, 3))));
  }
  int ok = 0;
  for (const std::string& line : lines) {
    const std::string answer = HandleLine(line);
    // Invalid UTF-8 is written as the escape \ufffd, which a reparse turns into the character.
    if (answer.find("\\ufffd") != std::string::npos) continue;
    const Json reparsed = Json::parse(answer);
    ok += reparsed.at("ok").get<bool>();
    EXPECT_EQ(answer, LimitsContractText(reparsed)) << line;
  }
  EXPECT_GT(ok, 100);
}

}  // namespace
}  // namespace mnemo::oracle
