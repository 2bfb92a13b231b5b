#pragma once
// One table per enumeration that maps each value to the name the reports, the
// JSON and the files use, so that the name of a value and the value of a name
// are written once (ToString and the *FromString readers both use the table).
//
//   constexpr auto kModeNames = MakeEnumNames<Mode>(
//       {{Mode::kAlgorithm1, "algorithm1"}, {Mode::kUncontrolled, "uncontrolled"}});
//
// A table lists every value of its enumeration in declaration order, row i
// naming the value whose integer is i; MakeEnumNames checks that at compile time.
// The enumerations named this way are numbered 0, 1, ... without gaps. A value
// outside the table (an integer cast to the enumeration) is named "?".

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace boundcheck {

template <typename E>
struct EnumName {
  E value;
  const char* name;
};

template <typename E, std::size_t N>
struct EnumNames {
  std::array<EnumName<E>, N> rows;

  // Row i names the value with integer i, for every i.
  constexpr bool InOrder() const {
    for (std::size_t i = 0; i < N; ++i) {
      if (static_cast<std::size_t>(rows[i].value) != i) return false;
    }
    return true;
  }

  constexpr const char* Name(E value) const {
    const auto i = static_cast<std::size_t>(value);
    return i < N ? rows[i].name : "?";
  }

  constexpr std::optional<E> Find(std::string_view name) const {
    for (const auto& row : rows) {
      if (name == row.name) return row.value;
    }
    return std::nullopt;
  }

  // The names in order (a reader's list of choices: row i of Names() names the value
  // with integer i).
  std::vector<std::string_view> Names() const {
    std::vector<std::string_view> out;
    for (const auto& row : rows) out.emplace_back(row.name);
    return out;
  }

  // The names in order, each between `quote`s, joined by ", " and, before the
  // last, by `last`: List() is "a, b or c"; List("\"", ", ") is "\"a\", \"b\", \"c\"".
  std::string List(std::string_view quote = {}, std::string_view last = " or ") const {
    std::string out;
    for (std::size_t i = 0; i < N; ++i) {
      if (i > 0) out += i + 1 == N ? last : std::string_view(", ");
      out.append(quote).append(rows[i].name).append(quote);
    }
    return out;
  }
};

// The table of `rows`, at compile time only: rows out of the enumeration's order
// (row i not naming the value with integer i) do not compile.
template <typename E, std::size_t N>
consteval EnumNames<E, N> MakeEnumNames(const EnumName<E> (&rows)[N]) {
  EnumNames<E, N> table{};
  for (std::size_t i = 0; i < N; ++i) table.rows[i] = rows[i];
  if (!table.InOrder()) throw "MakeEnumNames: row i must name the value whose integer is i";
  return table;
}

}  // namespace boundcheck
