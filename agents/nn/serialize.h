// The binary format of agents/nn's save/load (networks and optimiser states), version 1.
// Little-endian, no padding; floats stored as their IEEE-754 bits, so a round trip is bit-exact:
//
//   record  := magic "MNEMO-NN" (8 bytes) · u32 version (= 1) · u32 kind · body
//   Mlp  (kind 1): u32 input_dim · u32 n_hidden · u32 hidden[n_hidden] · u32 output_dim ·
//                  u32 activation · u32 head · u32 n_bounds · f32 low[n_bounds] · f32
//                  high[n_bounds] · u64 n_params · f32 θ[n_params]
//   ConvMlp (kind 3): an Mlp with a conv input stage (mlp.h): as kind 1 with u32 channels · u32
//                  height · u32 width · u32 filters · u32 kernel after input_dim
//   Adam (kind 2): f64 learning_rate · f64 beta1 · f64 beta2 · f64 eps · i64 step · u64 n ·
//                  f32 m[n] · f32 v[n]
// Records are self-delimiting, so a checkpoint can put several of them one after the other in one
// stream. Reading checks every size against the object being loaded and throws InvalidArgument
// naming the field ("mlp.hidden[1]: stored 64, this network has 256").
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <iosfwd>
#include <string>
#include <string_view>

namespace mnemo::nn {

inline constexpr char kFormatMagic[8] = {'M', 'N', 'E', 'M', 'O', '-', 'N', 'N'};
inline constexpr std::uint32_t kFormatVersion = 1;
enum class RecordKind : std::uint32_t { kMlp = 1, kAdam = 2, kConvMlp = 3 };

class BinaryWriter {
 public:
  explicit BinaryWriter(std::ostream& out) : out_(out) {}
  void Header(RecordKind kind);
  void U32(std::uint32_t v);
  void U64(std::uint64_t v);
  void I64(std::int64_t v);
  void F64(double v);
  void F32s(const float* data, std::size_t n);
  // u64 length · the bytes (an Rng's saved state, for instance).
  void String(const std::string& bytes);

 private:
  void Bytes(const void* data, std::size_t n);
  std::ostream& out_;
};

// Every read names its field: a short or failed read throws InvalidArgument("<field>: …").
class BinaryReader {
 public:
  explicit BinaryReader(std::istream& in) : in_(in) {}
  // Checks magic, version and kind; `record` ("mlp", "adam") prefixes the field names.
  void Header(RecordKind kind, std::string_view record);
  std::uint32_t U32(std::string_view field);
  std::uint64_t U64(std::string_view field);
  std::int64_t I64(std::string_view field);
  double F64(std::string_view field);
  void F32s(float* data, std::size_t n, std::string_view field);
  // What String wrote; a length above 1 MiB is refused as implausible before anything is read.
  std::string String(std::string_view field);
  // Reads a u32 and throws unless it equals `expected`: "<field>: stored X, this … has Y".
  void ExpectU32(std::uint32_t expected, std::string_view field, std::string_view what);
  void ExpectU64(std::uint64_t expected, std::string_view field, std::string_view what);

 private:
  void Bytes(void* data, std::size_t n, std::string_view field);
  std::istream& in_;
};

}  // namespace mnemo::nn
