#pragma once
// The closed sets of values a user names (a lane placement, a headland mode,
// a reverse policy, a steering mode, a pose format): one table of {name,
// value, help} per enum, declared beside the enum. The value of a name, the
// name of a value, the error for a name outside the set and the lists that
// --help, the Python package (rowpilot.CHOICES) and the docs give all come
// from that table, so that adding a value is one row.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rowpilot/core/error.hpp"

namespace rowpilot {

template <class T>
struct Named {
  using value_type = T;
  std::string_view name;  // as the user types it
  T value;
  std::string_view help;  // a few words for --help; empty when the name says it all
};

// The value `name` names in `table`, if any.
template <class Table>
[[nodiscard]] constexpr std::optional<typename Table::value_type::value_type> value_of(const Table& table, std::string_view name) noexcept {
  for (const auto& n : table) {
    if (n.name == name) return n.value;
  }
  return std::nullopt;
}

// The name of `value` in `table`; "?" for a value the table lacks.
template <class Table>
[[nodiscard]] constexpr std::string_view name_of(const Table& table, typename Table::value_type::value_type value) noexcept {
  for (const auto& n : table) {
    if (n.value == value) return n.name;
  }
  return "?";
}

// The names, in the table's order.
template <class Table>
[[nodiscard]] std::vector<std::string_view> names_of(const Table& table) {
  std::vector<std::string_view> out;
  out.reserve(table.size());
  for (const auto& n : table) out.push_back(n.name);
  return out;
}

// "a, b or c".
[[nodiscard]] std::string one_of(const std::vector<std::string_view>& names);

// "auto (every family), uturn (...), crab or pivot": the names with their
// help, for --help.
template <class Table>
[[nodiscard]] std::string described(const Table& table) {
  std::vector<std::string> parts;
  parts.reserve(table.size());
  for (const auto& n : table)
    parts.push_back(n.help.empty() ? std::string(n.name) : std::string(n.name) + " (" + std::string(n.help) + ")");
  std::vector<std::string_view> views(parts.begin(), parts.end());
  return one_of(views);
}

// The value `name` names; else bad input "<what>: 'name' is not a, b or c".
template <class Table>
[[nodiscard]] typename Table::value_type::value_type value_named(const Table& table, std::string_view name, std::string_view what) {
  if (const auto v = value_of(table, name)) return *v;
  throw_bad_input(std::string(what) + ": '" + std::string(name) + "' is not " + one_of(names_of(table)));
}

}  // namespace rowpilot
