// libFuzzer target for the oracle's request path (docs/oracle.md; issue 12): the parser, the shape
// and size limits, every op's handler and the serializer, for both backends, and the stream reader.
// An input is used three ways:
//   1. every line of it is one request (HandleLine, reference and fast backends; the libFuzzer
//      build of scripts/fuzz.sh has the reference backend only, see fuzz/CMakeLists.txt);
//   2. its first byte picks an op and the rest becomes that op's fields: `{"op":"NAME",` + rest,
//      so that every handler is reached from the first inputs on;
//   3. the whole input goes through RunOracle with a small line cap (chunked reading, CRLF, blank
//      lines, overlong lines).
// Every answer must be one line of valid JSON with "id" and "ok" first (a broken answer aborts).
// Built with clang -fsanitize=fuzzer by scripts/fuzz.sh; with any compiler, oracle_corpus_replay
// (fuzz/replay_main.cc) runs this function on every file of fuzz/corpus/oracle/ in ctest.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <string_view>

#include "cli/oracle/json_io.h"
#include "cli/oracle/ops.h"
#include "cli/oracle/oracle.h"

namespace {

using mnemo::oracle::Backend;
using mnemo::oracle::Json;

[[noreturn]] void Broken(std::string_view what, std::string_view answer) {
  std::fprintf(stderr, "oracle_fuzzer: %.*s: %.*s\n", static_cast<int>(what.size()), what.data(),
               static_cast<int>(answer.size() > 2000 ? 2000 : answer.size()), answer.data());
  std::abort();
}

// One answer: a single line of JSON, an object whose first members are "id" and "ok".
void CheckAnswer(std::string_view answer) {
  if (answer.find('\n') != std::string_view::npos) Broken("newline in an answer", answer);
  Json value;
  try {
    value = Json::parse(answer.begin(), answer.end());
  } catch (const Json::exception&) {
    Broken("an answer is not JSON", answer);
  }
  if (!value.is_object() || value.size() < 2) Broken("an answer is not an object", answer);
  auto it = value.begin();
  if (it.key() != "id" || (++it).key() != "ok" || !it->is_boolean())
    Broken("an answer does not start with id, ok", answer);
  if (!it->get<bool>() && !value.contains("error")) Broken("ok:false without an error", answer);
}

void Answer(std::string_view line, Backend backend) {
  CheckAnswer(mnemo::oracle::HandleLine(line, backend));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);

  // 1. Line by line.
  for (std::size_t start = 0; start <= input.size();) {
    std::size_t end = input.find('\n', start);
    if (end == std::string_view::npos) end = input.size();
    const std::string_view line = input.substr(start, end - start);
    Answer(line, Backend::kReference);
#ifndef MNEMO_FUZZ_REFERENCE_ONLY  // (the libFuzzer build has the reference table only)
    Answer(line, Backend::kFast);
#endif
    start = end + 1;
  }

  // 2. An op chosen by the first byte, the rest as its fields.
  if (!input.empty()) {
    const auto ops = mnemo::oracle::Ops();
    const auto& op = ops[static_cast<unsigned char>(input[0]) % ops.size()];
    std::string line = "{\"op\":\"";
    line += op.name;
    line += "\",";
    line += input.substr(1);
    Answer(line, Backend::kReference);
  }

  // 3. The stream reader, with a cap small enough for the fuzzer's inputs to cross it.
  std::istringstream in{std::string(input)};
  std::ostringstream out;
  if (!mnemo::oracle::RunOracle(in, out, Backend::kReference, {.max_line_bytes = 256}))
    Broken("RunOracle failed on a string stream", "");
  const std::string answers = out.str();
  for (std::size_t start = 0; start < answers.size();) {
    const std::size_t end = answers.find('\n', start);
    if (end == std::string::npos) Broken("the last answer has no newline", answers);
    CheckAnswer(std::string_view(answers).substr(start, end - start));
    start = end + 1;
  }
  return 0;
}
