# The oracle's libFuzzer target and its corpus replay (issue 12).
#
# oracle_corpus_replay: fuzz/oracle_fuzzer.cc's LLVMFuzzerTestOneInput with the replay main of
# replay_main.cc, built by any compiler; ctest runs it on every file of corpus/oracle/ (label cli,
# a few seconds; also under the asan preset).
#
# oracle_fuzzer (MNEMO_FUZZ=ON, clang only): the same function linked with libFuzzer (the reference
# backend only). scripts/fuzz.sh
# configures build-fuzz with clang, -fsanitize=fuzzer-no-link,address,undefined on every target,
# builds it and runs it on the corpus, merging what it finds.
option(MNEMO_FUZZ "Build the libFuzzer target oracle_fuzzer (clang; see scripts/fuzz.sh)" OFF)

add_executable(oracle_corpus_replay oracle_fuzzer.cc replay_main.cc)
target_link_libraries(oracle_corpus_replay PRIVATE mnemo_oracle)
if(MNEMO_BUILD_TESTS)
  add_test(NAME OracleFuzzCorpus.Replay
           COMMAND oracle_corpus_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/oracle)
  set_tests_properties(OracleFuzzCorpus.Replay PROPERTIES LABELS cli TIMEOUT 120)
endif()

if(MNEMO_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "MNEMO_FUZZ needs clang (libFuzzer): scripts/fuzz.sh configures it")
  endif()
  # The request path's sources with the reference-only backend table (reference_only_backend.cc):
  # no agents/ to build with clang. The fast backend is fuzzed by the replay only.
  add_executable(oracle_fuzzer oracle_fuzzer.cc reference_only_backend.cc
                 ${PROJECT_SOURCE_DIR}/cli/oracle/oracle.cc ${PROJECT_SOURCE_DIR}/cli/oracle/ops.cc
                 ${PROJECT_SOURCE_DIR}/cli/oracle/json_io.cc
                 ${PROJECT_SOURCE_DIR}/cli/oracle/op_readers.cc
                 ${PROJECT_SOURCE_DIR}/cli/oracle/version.cc)
  target_include_directories(oracle_fuzzer PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(oracle_fuzzer PRIVATE MNEMO_FUZZ_REFERENCE_ONLY
                                                   MNEMO_VERSION="${PROJECT_VERSION}")
  target_link_libraries(oracle_fuzzer PRIVATE mnemo::reference nlohmann_json::nlohmann_json
                                              fmt::fmt)
  target_link_options(oracle_fuzzer PRIVATE -fsanitize=fuzzer)
endif()
