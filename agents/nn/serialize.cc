#include "agents/nn/serialize.h"

#include <bit>
#include <cstring>
#include <istream>
#include <ostream>

#include "core/errors.h"

namespace mnemo::nn {

static_assert(std::endian::native == std::endian::little,
              "the agents/nn format is little-endian and written as raw host bytes");

void BinaryWriter::Bytes(const void* data, std::size_t n) {
  out_.write(static_cast<const char*>(data), static_cast<std::streamsize>(n));
}
void BinaryWriter::Header(RecordKind kind) {
  Bytes(kFormatMagic, sizeof kFormatMagic);
  U32(kFormatVersion);
  U32(static_cast<std::uint32_t>(kind));
}
void BinaryWriter::U32(std::uint32_t v) {
  Bytes(&v, sizeof v);
}
void BinaryWriter::U64(std::uint64_t v) {
  Bytes(&v, sizeof v);
}
void BinaryWriter::I64(std::int64_t v) {
  Bytes(&v, sizeof v);
}
void BinaryWriter::F64(double v) {
  Bytes(&v, sizeof v);
}
void BinaryWriter::F32s(const float* data, std::size_t n) {
  Bytes(data, n * sizeof(float));
}

void BinaryReader::Bytes(void* data, std::size_t n, std::string_view field) {
  in_.read(static_cast<char*>(data), static_cast<std::streamsize>(n));
  if (static_cast<std::size_t>(in_.gcount()) != n)
    ThrowInvalid(field, "the stream ended early (read " + std::to_string(in_.gcount()) + " of " +
                            std::to_string(n) + " bytes)");
}

void BinaryWriter::String(const std::string& bytes) {
  U64(bytes.size());
  Bytes(bytes.data(), bytes.size());
}

std::string BinaryReader::String(std::string_view field) {
  const std::uint64_t n = U64(field);
  if (n > (1u << 20)) ThrowInvalid(field, "implausible length (got " + std::to_string(n) + ")");
  std::string s(static_cast<std::size_t>(n), '\0');
  Bytes(s.data(), s.size(), field);
  return s;
}

void BinaryReader::Header(RecordKind kind, std::string_view record) {
  const std::string r(record);
  char magic[sizeof kFormatMagic];
  Bytes(magic, sizeof magic, r + ".magic");
  if (std::memcmp(magic, kFormatMagic, sizeof magic) != 0)
    ThrowInvalid(r + ".magic", "not an agents/nn record (expected \"MNEMO-NN\")");
  const std::uint32_t version = U32(r + ".version");
  if (version != kFormatVersion)
    ThrowInvalid(r + ".version", "unsupported format version (got " + std::to_string(version) +
                                     ", this build reads " + std::to_string(kFormatVersion) + ")");
  const std::uint32_t k = U32(r + ".kind");
  if (k != static_cast<std::uint32_t>(kind))
    ThrowInvalid(r + ".kind", "wrong record kind (got " + std::to_string(k) + ", expected " +
                                  std::to_string(static_cast<std::uint32_t>(kind)) + ")");
}

std::uint32_t BinaryReader::U32(std::string_view field) {
  std::uint32_t v;
  Bytes(&v, sizeof v, field);
  return v;
}
std::uint64_t BinaryReader::U64(std::string_view field) {
  std::uint64_t v;
  Bytes(&v, sizeof v, field);
  return v;
}
std::int64_t BinaryReader::I64(std::string_view field) {
  std::int64_t v;
  Bytes(&v, sizeof v, field);
  return v;
}
double BinaryReader::F64(std::string_view field) {
  double v;
  Bytes(&v, sizeof v, field);
  return v;
}
void BinaryReader::F32s(float* data, std::size_t n, std::string_view field) {
  Bytes(data, n * sizeof(float), field);
}

void BinaryReader::ExpectU32(std::uint32_t expected,
                             std::string_view field,
                             std::string_view what) {
  const std::uint32_t got = U32(field);
  if (got != expected)
    ThrowInvalid(field, "stored " + std::to_string(got) + ", " + std::string(what) + " has " +
                            std::to_string(expected));
}
void BinaryReader::ExpectU64(std::uint64_t expected,
                             std::string_view field,
                             std::string_view what) {
  const std::uint64_t got = U64(field);
  if (got != expected)
    ThrowInvalid(field, "stored " + std::to_string(got) + ", " + std::string(what) + " has " +
                            std::to_string(expected));
}

}  // namespace mnemo::nn
