// The tag that opens each agents/ checkpoint record outside agents/nn (replay buffer, DDPG, TD3
// agents): 8 magic bytes naming the record, then a u32 format version, little-endian like
// agents/nn/serialize.h, whose BinaryWriter / BinaryReader write the fields that follow.
#pragma once

#include <cstdint>
#include <cstring>
#include <istream>
#include <ostream>
#include <string>
#include <string_view>

#include "agents/nn/serialize.h"
#include "core/errors.h"

namespace mnemo::agents {

// `magic` must be exactly 8 characters ("MNEMO-RB").
inline void WriteRecordTag(std::ostream& out, std::string_view magic, std::uint32_t version) {
  out.write(magic.data(), 8);
  nn::BinaryWriter(out).U32(version);
}

// Throws InvalidArgument("<record>.magic: …" / "<record>.version: …") unless the stream holds
// this tag.
inline void ReadRecordTag(std::istream& in,
                          std::string_view magic,
                          std::uint32_t version,
                          std::string_view record) {
  const std::string r(record);
  char got[8] = {};
  in.read(got, 8);
  if (in.gcount() != 8) ThrowInvalid(r + ".magic", "the stream ended early");
  if (std::memcmp(got, magic.data(), 8) != 0)
    ThrowInvalid(r + ".magic", "not a " + r + " record (expected \"" + std::string(magic) +
                                   "\", got \"" + std::string(got, 8) + "\")");
  const std::uint32_t v = nn::BinaryReader(in).U32(r + ".version");
  if (v != version)
    ThrowInvalid(r + ".version", "unsupported format version (got " + std::to_string(v) +
                                     ", this build reads " + std::to_string(version) + ")");
}

}  // namespace mnemo::agents
