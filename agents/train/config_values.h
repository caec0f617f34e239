// Internal to agents/train: parsing one config value from a YAML node, and writing it back as
// YAML text that parses to the same value. Every error is InvalidArgument("<key>: ... (got v)").
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "reference/evolution_trace.h"

namespace mnemo::agents::config_values {

// The node as text for messages: its scalar, or its YAML flow form.
std::string Describe(const YAML::Node& node);
// The scalar's text; InvalidArgument "<key>: expected <what> (got ...)" for a list, map or null.
std::string Scalar(const YAML::Node& node, const std::string& key, std::string_view what);

double Number(const YAML::Node& node, const std::string& key);  // any finite-or-not double
// Integers accept "25000", "-3", and an integral number written as a float ("1e6", "2.0e4").
std::int64_t Int64(const YAML::Node& node, const std::string& key);
int Int(const YAML::Node& node, const std::string& key);
std::uint64_t Uint64(const YAML::Node& node, const std::string& key);  // >= 0
std::size_t Size(const YAML::Node& node, const std::string& key);      // >= 0
bool Bool(const YAML::Node& node, const std::string& key);             // true | false
std::string String(const YAML::Node& node, const std::string& key);
// A YAML sequence of integers ([256, 256]); an empty list is allowed (validation decides).
std::vector<int> IntList(const YAML::Node& node, const std::string& key);
// null / ~ → nullopt, else a number.
std::optional<double> OptionalNumber(const YAML::Node& node, const std::string& key);

// YAML text that reads back to the same value: shortest round-trip doubles ("0.98", "1e-08"),
// "[64, 64]", "null", quoted strings where YAML needs quotes.
std::string FormatNumber(double x);
std::string FormatInt(std::int64_t x);
std::string FormatUint(std::uint64_t x);
std::string FormatBool(bool b);
std::string FormatString(const std::string& s);
std::string FormatIntList(const std::vector<int>& v);
std::string FormatOptionalNumber(const std::optional<double>& x);

// The memories' eviction rule by name (reference/evolution_trace.h has no names for Eviction):
// "fifo" | "reservoir"; any other name throws naming `key`.
const char* EvictionName(Eviction e);
Eviction ParseEviction(const std::string& name, const std::string& key);

}  // namespace mnemo::agents::config_values
