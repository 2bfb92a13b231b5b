// The plant-file reader: TOML text -> validated Problem (see lib/plant_file.h
// and docs/plant-file.md, which documents every key).
//
// Every key error has one shape,
//   "<file>: key '<table.key>' is <what was found>, but must be <what is expected>",
// where <what was found> is "missing", a value as written ("2.5", "\"cauchy\""),
// a typed value for a wrong type ("the string \"2.48\""), or a shape ("a 2 x 3
// matrix"). Entries of arrays are named 'plant.A[1][0]' (0-based, row first).
// Only whole-file problems (cannot read, empty, malformed TOML) have a
// different, file-level shape. The reader stops at the first error.
//
// Order of checks (so that "the first error" is deterministic): unknown
// top-level keys, then `name`, then the tables in the order plant, disturbance,
// controller, bmsb, bound (and bound.constants), simulation; inside each table
// its unknown keys first (in document order), then its keys in the order of
// docs/plant-file.md.
#include "lib/plant_file.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "lib/bounded_file.h"
#include "lib/errors.h"
#include "lib/linalg.h"
#include "lib/noise_law.h"
#include "lib/plant_source.h"
#include "lib/plant_table.h"
#include "lib/require.h"
#include "lib/strings.h"

namespace boundcheck {
namespace {

// Symmetry and positive definiteness of a covariance / Gamma_sb matrix: the
// library's one rule each (lib/require.h: AsymmetricPair with kSymmetryRelTol,
// PositiveDefiniteFloor), here with messages that name the key. The matrix kept
// is (S + S^T) / 2.

// Up to this many entries a matrix is quoted in full in messages.
constexpr Eigen::Index kMaxQuotedEntries = 36;

// ---------------------------------------------------------------- formatting

// The characters of a safe `name` (lib/plant_file.h): ASCII letters, digits, '.', '_', '-'.
bool IsSafeNameChar(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
         c == '_' || c == '-';
}

// A double as the user would write it: shortest text that reads back exactly
// (fmt's default), e.g. 2.5, 5.98e-05, 1, inf, nan.
std::string Num(double v) { return fmt::format("{}", v); }

// A TOML float as TOML writes it: always with a '.', an exponent or nan/inf,
// so that 2.0 is not mistaken for the integer 2 in "is the float 2.0".
std::string FloatText(double v) {
  std::string s = Num(v);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // 'n': nan, inf
  return s;
}

// Quoted for a message; PrintableText keeps control sequences off the terminal.
std::string Quote(std::string_view s) { return fmt::format("\"{}\"", PrintableText(s)); }

std::string MatrixText(const Eigen::MatrixXd& M) {
  if (M.size() > kMaxQuotedEntries) return fmt::format("a {} x {} matrix", M.rows(), M.cols());
  std::string s = "[";
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    s += i ? ", [" : "[";
    for (Eigen::Index j = 0; j < M.cols(); ++j) s += (j ? ", " : "") + Num(M(i, j));
    s += "]";
  }
  return s + "]";
}

// What a node is, for wrong-type messages: "the string \"2.48\"", "a table", ...
std::string Describe(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::string: return "the string " + Quote(node.as_string()->get());
    case toml::node_type::integer: return fmt::format("the integer {}", node.as_integer()->get());
    case toml::node_type::floating_point:
      return "the float " + FloatText(node.as_floating_point()->get());
    case toml::node_type::boolean: return node.as_boolean()->get() ? "the boolean true"
                                                                   : "the boolean false";
    case toml::node_type::array: {
      const auto size = node.as_array()->size();
      return size ? fmt::format("an array of length {}", size) : "an empty array";
    }
    case toml::node_type::table: return "a table";
    case toml::node_type::date: return "a date";
    case toml::node_type::time: return "a time";
    case toml::node_type::date_time: return "a date-time";
    case toml::node_type::none: break;
  }
  return "an unknown TOML value";
}

// Optimal-string-alignment distance (Levenshtein plus adjacent transpositions),
// case-insensitive: "umax" -> "u_max" is 1, "U_max" -> "u_max" is 0.
std::size_t EditDistance(std::string_view a, std::string_view b) {
  const auto lower = [](char c) { return static_cast<char>(std::tolower(static_cast<unsigned char>(c))); };
  const std::size_t na = a.size(), nb = b.size();
  std::vector<std::vector<std::size_t>> d(na + 1, std::vector<std::size_t>(nb + 1));
  for (std::size_t i = 0; i <= na; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= nb; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= na; ++i) {
    for (std::size_t j = 1; j <= nb; ++j) {
      const std::size_t cost = lower(a[i - 1]) == lower(b[j - 1]) ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && lower(a[i - 1]) == lower(b[j - 2]) && lower(a[i - 2]) == lower(b[j - 1]))
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[na][nb];
}

// ---------------------------------------------------------------- the reader

// One TOML table being read, with its dotted path ("" for the root).
struct Table {
  const toml::table* table;
  std::string path;

  std::string Key(std::string_view name) const {
    return path.empty() ? std::string(name) : path + "." + std::string(name);
  }
  const toml::node* Get(std::string_view name) const { return table->get(name); }
};

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void Fail(const std::string& key, const std::string& found,
                         const std::string& expected) const {
    throw InputError(fmt::format("{}: key '{}' is {}, but must be {}", source_, PrintableText(key),
                                 found, expected));
  }

  // Rejects keys of `t` not in `known`, the first in document order, naming
  // the nearest known key.
  void CheckKnownKeys(const Table& t, const std::vector<std::string_view>& known) const {
    std::vector<std::pair<toml::source_position, std::string>> unknown;
    for (auto&& [key, value] : *t.table) {
      if (std::find(known.begin(), known.end(), key.str()) == known.end())
        unknown.emplace_back(key.source().begin, std::string(key.str()));
    }
    if (unknown.empty()) return;
    const auto first = std::min_element(unknown.begin(), unknown.end(), [](auto& x, auto& y) {
      return std::pair(x.first.line, x.first.column) < std::pair(y.first.line, y.first.column);
    });
    std::string_view nearest = known.front();
    for (std::string_view candidate : known) {
      if (EditDistance(first->second, candidate) < EditDistance(first->second, nearest))
        nearest = candidate;
    }
    std::string list;
    for (std::string_view candidate : known) list += (list.empty() ? "" : ", ") + std::string(candidate);
    Fail(t.Key(first->second), "unknown",
         fmt::format("one of {} (did you mean '{}'?)", list, nearest));
  }

  Table RequiredTable(const Table& parent, std::string_view name) const {
    const toml::node* node = parent.Get(name);
    if (!node) Fail(parent.Key(name), "missing", "a table");
    return AsTable(*node, parent.Key(name));
  }

  std::optional<Table> OptionalTable(const Table& parent, std::string_view name) const {
    const toml::node* node = parent.Get(name);
    if (!node) return std::nullopt;
    return AsTable(*node, parent.Key(name));
  }

  // A number (TOML integer or float), finite. `expected` describes the key in
  // full ("a number > 0") for missing / wrong-type messages.
  double Number(const toml::node& node, const std::string& key, const std::string& expected) const {
    double v = 0.0;
    if (const auto* i = node.as_integer()) {
      v = static_cast<double>(i->get());
    } else if (const auto* f = node.as_floating_point()) {
      v = f->get();
    } else {
      Fail(key, Describe(node), expected);
    }
    if (!std::isfinite(v)) Fail(key, Num(v), "finite");
    if (v != 0.0 && !(std::abs(v) >= kMinMagnitude && std::abs(v) <= kMaxMagnitude))
      Fail(key, Num(v),
           fmt::format("0 or of magnitude in [{}, {}] (beyond it the paper's constants under- "
                       "or overflow in double precision; docs/plant-file.md)",
                       Num(kMinMagnitude), Num(kMaxMagnitude)));
    return v;
  }

  double RequiredNumber(const Table& t, std::string_view name, const std::string& expected) const {
    const toml::node* node = t.Get(name);
    if (!node) Fail(t.Key(name), "missing", expected);
    return Number(*node, t.Key(name), expected);
  }

  std::optional<double> OptionalNumber(const Table& t, std::string_view name,
                                       const std::string& expected) const {
    const toml::node* node = t.Get(name);
    if (!node) return std::nullopt;
    return Number(*node, t.Key(name), expected);
  }

  // A value of TOML type T (std::int64_t, std::string or bool: an integer key
  // rejects a float, even 2.0), nullopt when the key is absent.
  template <typename T>
  std::optional<T> Optional(const Table& t, std::string_view name,
                            const std::string& expected) const {
    const toml::node* node = t.Get(name);
    if (!node) return std::nullopt;
    const auto* v = node->as<T>();
    if (!v) Fail(t.Key(name), Describe(*node), expected);
    return v->get();
  }

  std::int64_t RequiredInteger(const Table& t, std::string_view name,
                               const std::string& expected) const {
    const auto v = Optional<std::int64_t>(t, name, expected);
    if (!v) Fail(t.Key(name), "missing", expected);
    return *v;
  }

  // One of `choices`; returns its index.
  std::size_t Choice(const std::string& key, const std::string& value,
                     const std::vector<std::string_view>& choices) const {
    for (std::size_t i = 0; i < choices.size(); ++i)
      if (value == choices[i]) return i;
    Fail(key, Quote(value), "one of " + QuotedList(choices));
  }

  static std::string QuotedList(const std::vector<std::string_view>& choices) {
    std::string list;
    for (std::string_view c : choices) list += (list.empty() ? "" : ", ") + Quote(c);
    return list;
  }

  // A matrix: a non-empty array of non-empty rows of equal length, entries
  // finite numbers. Shape constraints are the caller's.
  Eigen::MatrixXd Matrix(const toml::node& node, const std::string& key,
                         const std::string& expected) const {
    const toml::array* rows = node.as_array();
    if (!rows) Fail(key, Describe(node), expected);
    if (rows->empty()) Fail(key, "an empty array", expected);
    Eigen::MatrixXd M;
    for (std::size_t i = 0; i < rows->size(); ++i) {
      const std::string row_key = fmt::format("{}[{}]", key, i);
      const toml::array* row = (*rows)[i].as_array();
      if (!row) Fail(row_key, Describe((*rows)[i]), "a row (an array of numbers)");
      if (row->empty()) Fail(row_key, "an empty array", "a row with at least one number");
      if (i == 0) {
        M.resize(static_cast<Eigen::Index>(rows->size()), static_cast<Eigen::Index>(row->size()));
      } else if (static_cast<Eigen::Index>(row->size()) != M.cols()) {
        Fail(row_key, fmt::format("a row of length {}", row->size()),
             fmt::format("of length {}, like {}[0]", M.cols(), key));
      }
      for (std::size_t j = 0; j < row->size(); ++j) {
        M(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) =
            Number((*row)[j], fmt::format("{}[{}]", row_key, j), "a number");
      }
    }
    return M;
  }

  Eigen::MatrixXd RequiredMatrix(const Table& t, std::string_view name,
                                 const std::string& expected) const {
    const toml::node* node = t.Get(name);
    if (!node) Fail(t.Key(name), "missing", expected);
    return Matrix(*node, t.Key(name), expected);
  }

  // A matrix of the given shape; `symbol` names it ("n x m"), `why` says where
  // the numbers come from.
  Eigen::MatrixXd ShapedMatrix(const Table& t, std::string_view name, Eigen::Index rows,
                               Eigen::Index cols, const std::string& symbol,
                               const std::string& why) const {
    const std::string shape = fmt::format("{} = {} x {}", symbol, rows, cols);
    const Eigen::MatrixXd M = RequiredMatrix(t, name, fmt::format("an {} matrix ({})", shape, why));
    if (M.rows() != rows || M.cols() != cols)
      Fail(t.Key(name), fmt::format("a {} x {} matrix", M.rows(), M.cols()),
           fmt::format("{} ({})", shape, why));
    return M;
  }

  Eigen::VectorXd Vector(const Table& t, std::string_view name, Eigen::Index length,
                         const std::string& why) const {
    const std::string key = t.Key(name);
    const std::string expected = fmt::format("an array of n = {} numbers ({})", length, why);
    const toml::node* node = t.Get(name);
    if (!node) Fail(key, "missing", expected);
    const toml::array* arr = node->as_array();
    if (!arr) Fail(key, Describe(*node), expected);
    if (static_cast<Eigen::Index>(arr->size()) != length)
      Fail(key, Describe(*node), fmt::format("of length n = {} ({})", length, why));
    Eigen::VectorXd v(length);
    for (Eigen::Index i = 0; i < length; ++i)
      v(i) = Number((*arr)[static_cast<std::size_t>(i)], fmt::format("{}[{}]", key, i), "a number");
    return v;
  }

  // Symmetric (relative tolerance kSymmetryRelTol) and numerically positive
  // definite; returns the symmetrised matrix.
  Eigen::MatrixXd SymmetricPositiveDefinite(const Eigen::MatrixXd& M, const std::string& key) const {
    if (const auto pair = AsymmetricPair(M)) {
      const auto [i, j] = *pair;
      Fail(key, MatrixText(M),
           fmt::format("symmetric (entries [{0}][{1}] = {2} and [{1}][{0}] = {3} differ by more "
                       "than {4} x the largest |entry|)",
                       i, j, Num(M(i, j)), Num(M(j, i)), Num(kSymmetryRelTol)));
    }
    const Eigen::MatrixXd S = 0.5 * (M + M.transpose());
    const Eigen::VectorXd eig = SymmetricEigenvalues(S);  // ascending
    const double threshold = PositiveDefiniteFloor(S.rows(), eig(eig.size() - 1));
    const Eigen::LLT<Eigen::MatrixXd> llt(S);
    if (eig(0) <= threshold || llt.info() != Eigen::Success)
      Fail(key, MatrixText(M),
           fmt::format("positive definite (its smallest eigenvalue is {:.6g}; it must exceed "
                       "n x machine epsilon x the largest eigenvalue = {:.6g})",
                       eig(0), threshold));
    return S;
  }

 private:
  Table AsTable(const toml::node& node, const std::string& key) const {
    const toml::table* table = node.as_table();
    if (!table) Fail(key, Describe(node), "a table");
    return Table{table, key};
  }

  std::string source_;
};

// ---------------------------------------------------------------- sections

void ReadPlant(const Reader& r, const Table& root, Problem& p) {
  const Table t = r.RequiredTable(root, "plant");
  r.CheckKnownKeys(t, {"A", "B", "x0"});
  p.A = r.RequiredMatrix(t, "A", "a square n x n matrix (an array of n rows of n numbers)");
  if (p.A.rows() != p.A.cols())
    r.Fail(t.Key("A"), fmt::format("a {} x {} matrix", p.A.rows(), p.A.cols()), "square (n x n)");
  const Eigen::Index n = p.A.rows();
  if (n > static_cast<Eigen::Index>(kMaxDimension))
    r.Fail(t.Key("A"), fmt::format("a {} x {} matrix", n, n),
           fmt::format("at most {0} x {0} (the largest state dimension boundcheck supports; "
                       "docs/plant-file.md)",
                       kMaxDimension));
  const std::string n_from_A = "n is the size of plant.A";
  p.B = r.RequiredMatrix(
      t, "B", fmt::format("an n x m matrix with n = {} rows ({})", n, n_from_A));
  if (p.B.rows() != n)
    r.Fail(t.Key("B"), fmt::format("a {} x {} matrix", p.B.rows(), p.B.cols()),
           fmt::format("n x m with n = {} rows ({})", n, n_from_A));
  if (p.B.cols() > static_cast<Eigen::Index>(kMaxDimension))
    r.Fail(t.Key("B"), fmt::format("a {} x {} matrix", p.B.rows(), p.B.cols()),
           fmt::format("of at most {} columns (the largest input dimension boundcheck supports; "
                       "docs/plant-file.md)",
                       kMaxDimension));
  p.x0 = r.Vector(t, "x0", n, n_from_A);
}

void ReadDisturbance(const Reader& r, const Table& root, Problem& p) {
  const Table t = r.RequiredTable(root, "disturbance");
  r.CheckKnownKeys(t, {"law", "covariance", "dof", "subgaussian_proxy"});
  // The names and parameters of the laws: lib/noise_law.h (kDisturbanceLaws).
  const std::vector<std::string_view> laws = DisturbanceLawNames();
  const std::string law_expected = "one of " + Reader::QuotedList(laws);
  const auto law = r.Optional<std::string>(t, "law", law_expected);
  if (!law) r.Fail(t.Key("law"), "missing", law_expected);
  const DisturbanceLawInfo& info = kDisturbanceLaws[r.Choice(t.Key("law"), *law, laws)];
  p.w_law = info.law;
  const Eigen::Index n = p.n();
  const Eigen::MatrixXd cov = r.ShapedMatrix(
      t, "covariance", n, n, "n x n",
      "symmetric positive definite; n is the size of plant.A");
  p.Sigma_W = r.SymmetricPositiveDefinite(cov, t.Key("covariance"));

  const std::string law_text = "disturbance.law = " + Quote(*law);
  const auto dof = r.OptionalNumber(t, "dof", "a number > 2");
  if (info.has_dof) {
    if (!dof) r.Fail(t.Key("dof"), "missing", "a number > 2 when " + law_text);
    if (*dof <= 2.0) r.Fail(t.Key("dof"), Num(*dof), "> 2");
    p.w_dof = *dof;
  } else if (dof) {
    r.Fail(t.Key("dof"), Num(*dof), "absent when " + law_text);
  }

  const auto proxy = r.OptionalNumber(t, "subgaussian_proxy", "a number > 0");
  if (proxy) {
    if (!info.sub_gaussian)
      r.Fail(t.Key("subgaussian_proxy"), Num(*proxy),
             fmt::format("absent when {} (a {} law is not sub-Gaussian)", law_text, info.display));
    if (*proxy <= 0.0) r.Fail(t.Key("subgaussian_proxy"), Num(*proxy), "> 0");
    // A variance proxy sigma^2 bounds the variance in every direction, so
    // sigma^2 >= lambda_max(Sigma_W) (ERRATA E4).
    const double lambda_max = SymmetricEigenvalues(p.Sigma_W).maxCoeff();
    if (*proxy < lambda_max * (1.0 - kSymmetryRelTol))
      r.Fail(t.Key("subgaussian_proxy"), Num(*proxy),
             fmt::format(">= lambda_max(disturbance.covariance) = {:.6g}", lambda_max));
    p.w_subgaussian_proxy = *proxy;
  }
}

void ReadController(const Reader& r, const Table& root, Problem& p) {
  const Table t = r.RequiredTable(root, "controller");
  r.CheckKnownKeys(t, {"u_max", "excitation", "kappa", "excitation_law", "A0", "B0"});
  p.u_max = r.RequiredNumber(t, "u_max", "a number > 0");
  if (p.u_max <= 0.0) r.Fail(t.Key("u_max"), Num(p.u_max), "> 0");
  p.C = r.RequiredNumber(t, "excitation", "a number in (0, controller.u_max)");
  if (p.C <= 0.0) r.Fail(t.Key("excitation"), Num(p.C), "> 0");
  if (p.C >= p.u_max)
    r.Fail(t.Key("excitation"), Num(p.C), "< controller.u_max = " + Num(p.u_max));

  const int n = p.n();
  const std::string kappa_range = fmt::format("in [1, n] = [1, {}]", n);
  const auto kappa = r.Optional<std::int64_t>(t, "kappa", "an integer " + kappa_range);
  if (kappa) {
    if (*kappa < 1 || *kappa > n) r.Fail(t.Key("kappa"), fmt::format("{}", *kappa), kappa_range);
    p.kappa = static_cast<int>(*kappa);
    p.kappa_given = true;
  } else {
    p.kappa = ControllabilityIndex(p.A, p.B);
    p.kappa_given = false;
    if (p.kappa == 0)
      r.Fail(t.Key("kappa"), "missing",
             "given, because (plant.A, plant.B) is not controllable (the default is the "
             "controllability index)");
  }

  // The names of the laws: lib/noise_law.h (kExcitationLaws).
  const std::vector<std::string_view> v_laws = ExcitationLawNames();
  const auto v_law =
      r.Optional<std::string>(t, "excitation_law", "one of " + Reader::QuotedList(v_laws));
  p.v_law = v_law ? kExcitationLaws[r.Choice(t.Key("excitation_law"), *v_law, v_laws)].law
                  : kDefaultExcitationLaw;

  p.A0 = r.ShapedMatrix(t, "A0", n, n, "n x n", "n is the size of plant.A");
  p.B0 = r.ShapedMatrix(t, "B0", n, p.m(), "n x m", "the shape of plant.B");
  if ((p.B0.array() == 0.0).all()) r.Fail(t.Key("B0"), MatrixText(p.B0), "nonzero");
}

// The scales of e^{|Vbar|} and e^{|Wbar|} (kMaxExcitationReach and
// kMaxSubsampledNoiseVariance in lib/plant_file.h): after [controller], when
// kappa is known.
void CheckExponentiatedScales(const Reader& r, const Table& root, const Problem& p) {
  const Eigen::Index n = p.A.rows();
  // Sigma_Wbar (of rank n) matters only where M_Wbar needs randomized QMC.
  const bool noise_rqmc = !GaussianNormHasQuadrature(static_cast<int>(n));
  Eigen::MatrixXd power = Eigen::MatrixXd::Identity(n, n);  // A^i
  double image = 0.0;                                        // sum_{i<kappa} ||A^i B||
  Eigen::MatrixXd Sigma_Wbar = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < p.kappa; ++i) {
    image += SpectralNorm(power * p.B);
    if (noise_rqmc) Sigma_Wbar += power * p.Sigma_W * power.transpose();
    power = power * p.A;
  }
  const bool rqmc = !UniformImageHasQuadrature(p.kappa, p.m());
  const double limit = rqmc ? kMaxExcitationReachRqmc : kMaxExcitationReach;
  const double reach = p.C * image;
  if (!(reach <= limit)) {
    const Table t = r.RequiredTable(root, "controller");
    r.Fail(t.Key("excitation"), Num(p.C),
           fmt::format("at most {:.6g} here: C sum_{{i<kappa}} ||A^i B|| = {:.6g} x {:.6g} = "
                       "{:.6g} must be <= {:.0e} {}, since M_Vbar = ln E e^(|Vbar|) "
                       "exponentiates it (rescale the units of plant.B or the input; "
                       "docs/plant-file.md, \"Admissible ranges\")",
                       limit / image, p.C, image, reach, limit,
                       rqmc ? "when kappa m > 3 (randomized QMC)"
                            : "when kappa m <= 3 (quadrature)"));
  }
  if (noise_rqmc) {
    const double lambda_max = SymmetricEigenvalues(Sigma_Wbar).maxCoeff();
    if (!(lambda_max <= kMaxSubsampledNoiseVariance)) {
      const Table t = r.RequiredTable(root, "disturbance");
      r.Fail(t.Key("covariance"), MatrixText(p.Sigma_W),
             fmt::format("smaller: the largest eigenvalue of Sigma_Wbar = sum_{{i<kappa}} A^i "
                         "Sigma_W A^i^T is {:.6g}, but must be <= {:.0e} when n > 3, since "
                         "M_Wbar = ln E e^(|Wbar|) (randomized QMC) exponentiates |Wbar| "
                         "(rescale the units of the state; docs/plant-file.md, "
                         "\"Admissible ranges\")",
                         lambda_max, kMaxSubsampledNoiseVariance));
    }
  }
}

void ReadBmsb(const Reader& r, const Table& root, Problem& p) {
  const Table t = r.RequiredTable(root, "bmsb");
  r.CheckKnownKeys(t, {"k", "gamma_sb", "p", "certify", "target", "target_tau", "directions"});
  BmsbSpec& b = p.bmsb;
  b.certify = r.Optional<bool>(t, "certify", "a boolean").value_or(false);
  const std::vector<std::string_view> targets = kBmsbTargetNames.Names();
  const auto target = r.Optional<std::string>(t, "target", "one of " + Reader::QuotedList(targets));
  if (target) b.target = kBmsbTargetNames.rows[r.Choice(t.Key("target"), *target, targets)].value;
  const std::vector<std::string_view> directions = kBmsbDirectionsNames.Names();
  const auto dirs =
      r.Optional<std::string>(t, "directions", "one of " + Reader::QuotedList(directions));
  if (dirs) {
    b.directions =
        kBmsbDirectionsNames.rows[r.Choice(t.Key("directions"), *dirs, directions)].value;
    // The propagated directions see every state direction through B (rank B = n); the
    // kappa-step form for rank B < n is not proved (docs/bmsb-certificate.md, section 13).
    const int rank_B = NumericalRank(p.B);
    if (b.directions == BmsbDirections::kPropagated && rank_B < p.n()) {
      r.Fail(t.Key("directions"), Quote(*dirs),
             fmt::format("\"noise\" when rank B = {} < n = {} (the propagated directions need "
                         "B of rank n; docs/bmsb-certificate.md, section 13)",
                         rank_B, p.n()));
    }
  }
  const auto target_tau = r.OptionalNumber(t, "target_tau", "a number >= 0");
  if (target_tau) {
    if (*target_tau < 0.0) r.Fail(t.Key("target_tau"), Num(*target_tau), ">= 0");
    b.target_tau = *target_tau;
  }
  // Without a certificate the three constants are the user's (assump:bmsb).
  const std::string unless = b.certify ? "" : " (or set bmsb.certify = true)";

  const std::string k_expected = "an integer >= 1" + unless;
  const auto k = r.Optional<std::int64_t>(t, "k", k_expected);
  if (!k && !b.certify) r.Fail(t.Key("k"), "missing", k_expected);
  if (k) {
    if (*k < 1) r.Fail(t.Key("k"), fmt::format("{}", *k), ">= 1");
    if (*k > std::numeric_limits<int>::max())
      r.Fail(t.Key("k"), fmt::format("{}", *k),
             fmt::format("<= {}", std::numeric_limits<int>::max()));
    b.k = static_cast<int>(*k);
  }

  const Eigen::Index d = p.n() + p.m();
  const std::string g_key = t.Key("gamma_sb");
  const std::string g_why = "n + m is the size of Z_t = (X_{t-1}, U_{t-1})";
  const std::string g_expected =
      fmt::format("a number > 0 (times the identity) or an (n+m) x (n+m) = {} x {} symmetric "
                  "positive definite matrix ({}){}",
                  d, d, g_why, unless);
  if (const toml::node* g = t.Get("gamma_sb")) {
    if (g->is_array()) {
      const Eigen::MatrixXd G = r.Matrix(*g, g_key, g_expected);
      if (G.rows() != d || G.cols() != d)
        r.Fail(g_key, fmt::format("a {} x {} matrix", G.rows(), G.cols()),
               fmt::format("(n+m) x (n+m) = {} x {} ({})", d, d, g_why));
      b.Gamma_sb = r.SymmetricPositiveDefinite(G, g_key);
    } else {
      const double gamma = r.Number(*g, g_key, g_expected);
      if (gamma <= 0.0) r.Fail(g_key, Num(gamma), "> 0");
      b.Gamma_sb = gamma * Eigen::MatrixXd::Identity(d, d);
    }
  } else if (!b.certify) {
    r.Fail(g_key, "missing", g_expected);
  }

  const std::string p_expected = "a number in (0, 1]" + unless;
  const auto prob = r.OptionalNumber(t, "p", p_expected);
  if (!prob && !b.certify) r.Fail(t.Key("p"), "missing", p_expected);
  if (prob) {
    if (*prob <= 0.0 || *prob > 1.0) r.Fail(t.Key("p"), Num(*prob), "in (0, 1]");
    b.p = *prob;
  }
}

void ReadBound(const Reader& r, const Table& root, Problem& p) {
  const Table t = r.RequiredTable(root, "bound");
  r.CheckKnownKeys(t, {"delta", "epsilon", "constants"});
  p.delta = r.RequiredNumber(t, "delta", "a number in (0, 1)");
  if (p.delta <= 0.0 || p.delta >= 1.0) r.Fail(t.Key("delta"), Num(p.delta), "in (0, 1)");
  p.epsilon = r.OptionalNumber(t, "epsilon", "a number > 0");
  if (p.epsilon && *p.epsilon <= 0.0) r.Fail(t.Key("epsilon"), Num(*p.epsilon), "> 0");

  p.estim_profile = EstimProfile{};
  if (const auto c = r.OptionalTable(t, "constants")) {
    r.CheckKnownKeys(*c, {"c_err", "c_T", "c_p"});
    const auto read = [&](std::string_view name, double& field) {
      if (const auto v = r.OptionalNumber(*c, name, "a number > 0")) {
        if (*v <= 0.0) r.Fail(c->Key(name), Num(*v), "> 0");
        field = *v;
      }
    };
    read("c_err", p.estim_profile.c_err);
    read("c_T", p.estim_profile.c_T);
    read("c_p", p.estim_profile.c_p);
  }
}

void ReadSimulation(const Reader& r, const Table& root, Problem& p) {
  p.simulation = SimulationSpec{};
  const auto t = r.OptionalTable(root, "simulation");
  if (!t) return;
  r.CheckKnownKeys(*t, {"trials", "horizon", "seed"});
  if (const auto v = r.Optional<std::int64_t>(*t, "trials", "an integer >= 1")) {
    if (*v < 1) r.Fail(t->Key("trials"), fmt::format("{}", *v), ">= 1");
    p.simulation.trials = *v;
  }
  if (const auto v = r.Optional<std::int64_t>(*t, "horizon", "an integer >= 1")) {
    if (*v < 1) r.Fail(t->Key("horizon"), fmt::format("{}", *v), ">= 1");
    p.simulation.horizon = *v;
  }
  if (const auto v = r.Optional<std::int64_t>(*t, "seed", "an integer >= 0")) {
    if (*v < 0) r.Fail(t->Key("seed"), fmt::format("{}", *v), ">= 0");
    p.simulation.seed = static_cast<std::uint64_t>(*v);
  }
}

void ReadName(const Reader& r, const Table& root, const std::string& source_name, Problem& p) {
  const std::string expected = fmt::format(
      "a string of 1 to {} letters, digits, '.', '_' or '-', not starting with '.' (it names "
      "the report folder and appears in figure titles)",
      kMaxNameLength);
  const auto name = r.Optional<std::string>(root, "name", expected);
  if (!name) {
    p.name = DefaultPlantName(source_name);
    return;
  }
  if (!IsSafePlantName(*name)) r.Fail("name", Quote(*name), expected);
  p.name = *name;
}

// ---------------------------------------------------------------- limits before toml++

// What a number token of TOML text violates when no double or 64-bit integer
// holds it ("" when it is in range, or is no number at all: toml++ then says
// what it is). A float beyond a double (1e400) or below its smallest subnormal
// with a nonzero mantissa (1e-400, which strtod rounds to 0 and would silently
// become 0) breaks the plant-file rule of Reader::Number; an integer beyond 64
// bits breaks the rule of a TOML integer.
std::string_view NumberRangeProblem(std::string_view token) {
  constexpr std::string_view integer_rule =
      "an integer in [-9223372036854775808, 9223372036854775807] (64 bits)";
  // Reader::Number's rule (kMinMagnitude, kMaxMagnitude), which such a number breaks.
  constexpr std::string_view float_rule =
      "0 or of magnitude in [1e-100, 1e+100] (it is beyond the range of a double; "
      "docs/plant-file.md)";
  static_assert(kMinMagnitude == 1e-100 && kMaxMagnitude == 1e100, "float_rule names them");
  std::string_view t = token;
  bool negative = false;
  if (!t.empty() && (t[0] == '+' || t[0] == '-')) {
    negative = t[0] == '-';
    t.remove_prefix(1);
  }
  // inf, nan (the reader says "finite") and words (toml++ says what they are)
  if (t.empty() || std::isdigit(static_cast<unsigned char>(t[0])) == 0) return "";
  constexpr std::uint64_t kMaxU64 = std::numeric_limits<std::uint64_t>::max();
  constexpr std::uint64_t kMaxI64 = std::numeric_limits<std::int64_t>::max();
  if (t.size() > 2 && t[0] == '0' && (t[1] == 'x' || t[1] == 'o' || t[1] == 'b')) {
    const unsigned base = t[1] == 'x' ? 16 : t[1] == 'o' ? 8 : 2;
    std::uint64_t v = 0;
    for (const char c : t.substr(2)) {
      if (c == '_') continue;
      const auto u = static_cast<unsigned char>(std::tolower(static_cast<unsigned char>(c)));
      const unsigned d = u >= '0' && u <= '9' ? u - '0' : u >= 'a' && u <= 'f' ? u - 'a' + 10 : 99;
      if (d >= base) return "";
      if (v > (kMaxU64 - d) / base) return integer_rule;
      v = v * base + d;
    }
    return v > kMaxI64 ? integer_rule : "";
  }
  std::string plain;  // without the '_' separators
  for (const char c : t) {
    if (c == '_') continue;
    if (std::isdigit(static_cast<unsigned char>(c)) == 0 && c != '.' && c != 'e' && c != 'E' &&
        c != '+' && c != '-')
      return "";  // a date, a time, a word
    plain += c;
  }
  if (plain.find_first_of(".eE") == std::string::npos) {
    if (plain.find_first_not_of("0123456789") != std::string::npos) return "";  // 1979-05-27
    std::uint64_t v = 0;
    for (const char c : plain) {
      const auto d = static_cast<std::uint64_t>(c - '0');
      if (v > (kMaxU64 - d) / 10) return integer_rule;
      v = v * 10 + d;
    }
    return v > (negative ? kMaxI64 + 1 : kMaxI64) ? integer_rule : "";
  }
  double v = 0.0;
  const auto [end, ec] = std::from_chars(plain.data(), plain.data() + plain.size(), v);
  if (end != plain.data() + plain.size()) return "";  // malformed: toml++'s message
  const std::size_t exponent = plain.find_first_of("eE");
  const bool nonzero = plain.substr(0, exponent).find_first_of("123456789") != std::string::npos;
  if (ec == std::errc::result_out_of_range || std::isinf(v) || (v == 0.0 && nonzero))
    return float_rule;
  return "";
}

}  // namespace

bool RequireTomlWithinLimits(std::string_view text, const std::string& source_name) {
  // A light reading of the TOML grammar, enough to know for each character
  // whether it is in a comment, a string, a key or a value, and how deep the
  // value being read sits: tables from [headers] and dotted keys, one level per
  // array and per inline table. It never decides validity (toml++ does); on
  // invalid text its depth can only be overestimated, which is harmless.
  struct Frame {
    bool inline_table;  // else an array
    int depth;          // of the elements (array) or of the table itself (inline)
    std::string path;
    std::size_t index = 0;  // of the array element being read
  };
  std::vector<Frame> stack;
  std::string table_path;     // of the last [header]
  int table_depth = 0;
  bool key_mode = true;       // reading a key (else a value)
  bool header = false;        // inside [header] or [[header]]
  bool array_header = false;
  std::vector<std::string> parts;  // of the dotted key being read
  std::string part;
  std::string value_path;  // of the value being read, for messages
  int value_depth = 0;
  bool comment = false;
  std::size_t line = 1, column = 1;
  const auto at = [&](std::size_t j, char c) { return j < text.size() && text[j] == c; };
  const auto too_deep = [&](int depth) {
    if (depth <= kMaxPlantNesting) return;
    throw InputError(fmt::format(
        "{}: malformed TOML at line {}, column {}: the nesting of tables, dotted keys, arrays "
        "and inline tables is {} deep, but must be at most {} deep (docs/plant-file.md, "
        "\"Limits\")",
        source_name, line, column, depth, kMaxPlantNesting));
  };
  const auto key_base = [&]() -> std::pair<std::string, int> {
    if (header) return {"", array_header ? 1 : 0};
    if (!stack.empty() && stack.back().inline_table) return {stack.back().path, stack.back().depth};
    return {table_path, table_depth};
  };
  const auto join = [](const std::string& prefix, const std::vector<std::string>& names) {
    std::string path = prefix;
    for (const std::string& n : names) path += (path.empty() ? "" : ".") + n;
    return path;
  };
  // The value read is an element of the innermost array (its path is made only
  // when needed: a row can have millions of entries).
  bool in_element = false;
  const auto element = [&]() {
    value_depth = stack.back().depth;
    in_element = true;
  };
  const auto path_of_value = [&]() {
    if (!in_element || stack.empty() || stack.back().inline_table) return value_path;
    return fmt::format("{}[{}]", stack.back().path, stack.back().index);
  };
  for (std::size_t i = 0; i < text.size(); ++i, ++column) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      column = 0;
      if (stack.empty()) {  // a new line: a new key, outside any [header]
        key_mode = true;
        header = false;
        parts.clear();
        part.clear();
      }
      continue;
    }
    if (c == '#') {  // a comment, to the end of the line
      comment = true;
      while (i + 1 < text.size() && text[i + 1] != '\n') {
        ++i;
        ++column;
      }
      continue;
    }
    if (c == '"' || c == '\'') {  // a string, kept as a key part when in a key
      const bool basic = c == '"';
      const bool multi = at(i + 1, c) && at(i + 2, c);
      std::string content;
      i += multi ? 3 : 1;
      column += multi ? 3 : 1;
      for (; i < text.size(); ++i, ++column) {
        const char s = text[i];
        if (s == '\n') {
          ++line;
          column = 0;
          if (!multi) break;  // unterminated: toml++ says so
        }
        if (basic && s == '\\' && i + 1 < text.size()) {
          content += s;
          content += text[++i];
          ++column;
          if (text[i] == '\n') {  // a line-ending backslash of a multi-line string
            ++line;
            column = 0;
          }
          continue;
        }
        if (s == c && (!multi || (at(i + 1, c) && at(i + 2, c)))) {
          if (multi) {
            i += 2;
            column += 2;
            while (at(i + 1, c)) {  // up to two quotes of content before the delimiter
              ++i;
              ++column;
            }
          }
          break;
        }
        content += s;
      }
      if (key_mode) part += content;
      continue;
    }
    if (key_mode) {
      if (c == '[' && stack.empty() && !header && parts.empty() && part.empty()) {
        header = true;
        array_header = at(i + 1, '[');
        if (array_header) {
          ++i;
          ++column;
        }
      } else if (c == ']' && header) {
        parts.push_back(part);
        table_path = join("", parts);
        table_depth = static_cast<int>(parts.size()) + (array_header ? 1 : 0);
        too_deep(table_depth);
        if (array_header && at(i + 1, ']')) {
          ++i;
          ++column;
        }
        header = false;
        parts.clear();
        part.clear();
      } else if (c == '.') {
        parts.push_back(part);
        part.clear();
        too_deep(key_base().second + static_cast<int>(parts.size()) + 1);
      } else if (c == '=' && !header) {
        parts.push_back(part);
        const auto [base, depth] = key_base();
        value_path = join(base, parts);
        in_element = false;
        value_depth = depth + static_cast<int>(parts.size());
        too_deep(value_depth);
        key_mode = false;
        parts.clear();
        part.clear();
      } else if (c == '}' && !stack.empty() && stack.back().inline_table) {
        stack.pop_back();  // {} or a trailing ',': toml++ judges
        key_mode = false;
        in_element = !stack.empty() && !stack.back().inline_table;
        if (in_element) value_depth = stack.back().depth;
      } else if (c != ' ' && c != '\t' && c != '\r') {
        part += c;
      }
      continue;
    }
    // A value.
    if (c == '[') {
      too_deep(value_depth + 1);
      stack.push_back(Frame{false, value_depth + 1, path_of_value()});
      element();
    } else if (c == '{') {
      stack.push_back(Frame{true, value_depth, path_of_value()});
      key_mode = true;
      parts.clear();
      part.clear();
    } else if (c == ',') {
      if (!stack.empty() && stack.back().inline_table) {
        key_mode = true;
        parts.clear();
        part.clear();
      } else if (!stack.empty()) {
        ++stack.back().index;
        element();
      }
    } else if (c == ']' || c == '}') {
      if (!stack.empty() && stack.back().inline_table == (c == '}')) {
        stack.pop_back();
        in_element = !stack.empty() && !stack.back().inline_table;
        if (in_element) value_depth = stack.back().depth;
      }
    } else if (c != ' ' && c != '\t' && c != '\r') {
      std::size_t end = i + 1;
      while (end < text.size() && std::string_view(" \t\r\n,[]{}#=\"'").find(text[end]) ==
                                      std::string_view::npos)
        ++end;
      const std::string_view token = text.substr(i, end - i);
      const std::string_view problem = NumberRangeProblem(token);
      if (!problem.empty())
        throw InputError(fmt::format("{}: key '{}' is {}, but must be {}", source_name,
                                     PrintableText(path_of_value()), PrintableText(token, 40),
                                     problem));
      column += end - i - 1;
      i = end - 1;
    }
  }
  return comment;
}

std::string_view WithoutByteOrderMark(std::string_view text) {
  constexpr std::string_view kBom = "\xEF\xBB\xBF";
  if (text.substr(0, kBom.size()) == kBom) text.remove_prefix(kBom.size());
  return text;
}

void RequirePlantTextSize(std::string_view text, const std::string& source_name) {
  if (text.size() > kMaxPlantFileBytes)
    throw InputError(fmt::format("{}: the plant file has {} bytes, but must have at most {} "
                                 "(docs/plant-file.md, \"Limits\")",
                                 source_name, text.size(), kMaxPlantFileBytes));
}

bool IsSafePlantName(std::string_view name) {
  if (name.empty() || name.size() > kMaxNameLength || name.front() == '.') return false;
  return std::all_of(name.begin(), name.end(), IsSafeNameChar);
}

std::string DefaultPlantName(const std::string& source_name) {
  std::string name = std::filesystem::path(source_name).stem().string();
  for (char& c : name) {
    if (!IsSafeNameChar(c)) c = '_';
  }
  name.erase(0, name.find_first_not_of('.'));
  if (name.size() > kMaxNameLength) name.resize(kMaxNameLength);
  return name.empty() ? "plant" : name;
}

std::string PrintableText(std::string_view text, std::size_t max_chars) {
  std::string out;
  for (char c : text) {
    const auto u = static_cast<unsigned char>(c);
    out += u >= 0x20 && u < 0x7f ? std::string(1, c) : fmt::format("\\x{:02x}", u);
    if (out.size() >= max_chars) return out + "...";
  }
  return out;
}

// A code point as TOML's basic-string escape: \uXXXX, or \UXXXXXXXX beyond U+FFFF.
std::string TomlEscapeOf(char32_t code) {
  return code > 0xFFFF ? fmt::format("\\U{:08X}", static_cast<std::uint32_t>(code))
                       : fmt::format("\\u{:04X}", static_cast<std::uint32_t>(code));
}

std::string AsciiTomlText(std::string_view text, const std::string& source_name) {
  enum class In { kCode, kComment, kBasic, kLiteral, kMultiBasic, kMultiLiteral };
  In in = In::kCode;
  std::size_t line = 1, column = 1;
  std::size_t i = 0;
  std::string out;
  out.reserve(text.size() + text.size() / 8);
  const auto at = [&](std::size_t j, char c) { return j < text.size() && text[j] == c; };
  // Copies the rest of a run of `quote`s starting at i (copied already) and moves i
  // to its last.
  const auto copy_run = [&](char quote) {
    while (at(i + 1, quote)) {
      ++i;
      ++column;
      out += quote;
    }
  };
  // The last character of code before i other than a space or a tab ('\n' at the
  // start of a line): a quote opens a string only after one of "=[,{." or at the
  // start of a line, where TOML has a key or a value. Elsewhere (`0"...`) toml++
  // does not read a string where this scan would (the fuzzer's `[[0"x=[[1\u00A1]]`).
  char previous = '\n';
  // A literal string holding a non-ASCII character is written as the basic string of
  // the same value: from `literal_at` (its opening delimiter in `out`) on, `out`
  // holds its raw text until it closes.
  std::size_t literal_at = 0;
  std::size_t literal_quotes = 1;  // 1 or 3
  bool literal_non_ascii = false;
  const auto rewrite_literal = [&](bool closed) {
    if (!literal_non_ascii) return;
    literal_non_ascii = false;
    const std::string raw = out.substr(literal_at + literal_quotes);
    const std::string_view content =
        std::string_view(raw).substr(0, raw.size() - (closed ? literal_quotes : 0));
    const std::string delimiter(literal_quotes, '"');
    out.resize(literal_at);
    out += delimiter;
    for (std::size_t k = 0; k < content.size(); ++k) {
      const char c = content[k];
      if (c == '"' || c == '\\') {
        out += '\\';
        out += c;
      } else if (static_cast<unsigned char>(c) < 0x80) {
        out += c;
      } else {
        const Utf8Char ch = *DecodeUtf8At(content, k);  // validated when copied
        out += TomlEscapeOf(ch.code);
        k += ch.length - 1;
      }
    }
    if (closed) out += delimiter;
  };
  const auto refuse = [&](const std::string& what) {
    throw InputError(
        fmt::format("{}: malformed TOML at line {}, column {}: {}", source_name, line, column, what));
  };
  for (; i < text.size(); ++i, ++column) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      column = 0;
      if (in == In::kLiteral) rewrite_literal(false);  // unclosed: toml++ refuses it
      if (in != In::kMultiBasic && in != In::kMultiLiteral) in = In::kCode;
      if (in == In::kCode) previous = '\n';
      out += c;
      continue;
    }
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x80) {
      std::size_t end = i + 1;
      while (end < text.size() && (static_cast<unsigned char>(text[end]) & 0xC0) == 0x80) ++end;
      const std::string shown = PrintableText(text.substr(i, end - i));
      if (in == In::kCode || in == In::kMultiBasic) {
        refuse(fmt::format(
            "a non-ASCII character ('{}') {}; TOML allows one only in a comment or a string, "
            "and boundcheck only in a comment, a one-line string or a '''literal''' string",
            shown,
            in == In::kCode ? "outside a string or a comment" : "in a \"\"\"multi-line\"\"\" string"));
      }
      const std::optional<Utf8Char> ch = DecodeUtf8At(text, i);
      if (!ch) refuse(fmt::format("the bytes '{}' are not UTF-8 (TOML text is UTF-8)", shown));
      // toml++ sees ASCII only: in a comment a '?' for each character (a comment is
      // dropped), in a basic string the character's escape (the same value), in a
      // literal string the character until the string is rewritten as a basic one.
      if (in == In::kComment) {
        out += '?';
      } else if (in == In::kBasic) {
        out += TomlEscapeOf(ch->code);
      } else {
        out.append(text.substr(i, ch->length));
        literal_non_ascii = true;
      }
      i += ch->length - 1;  // a column is a character
      continue;
    }
    out += c;
    switch (in) {
      case In::kCode:
        if (c == '#') {
          in = In::kComment;
        } else if (c == '"' || c == '\'') {
          if (std::string_view("\n=[,{.").find(previous) == std::string_view::npos) {
            refuse(fmt::format("a quote after '{}' cannot open a string (a string starts a key or a "
                               "value)",
                               PrintableText(std::string_view(&previous, 1))));
          }
          previous = c;
          const bool basic = c == '"';
          const bool multi = at(i + 1, c) && at(i + 2, c);
          in = basic ? (multi ? In::kMultiBasic : In::kBasic)
                     : (multi ? In::kMultiLiteral : In::kLiteral);
          if (!basic) {
            literal_at = out.size() - 1;
            literal_quotes = multi ? 3 : 1;
            literal_non_ascii = false;
          }
          if (multi) {  // past the opening delimiter's other two quotes
            out += c;
            out += c;
            i += 2;
            column += 2;
          }
        } else if (c != ' ' && c != '\t' && c != '\r') {
          previous = c;  // a closed string leaves its quote here
        }
        break;
      case In::kComment:
        break;
      case In::kBasic:
      case In::kMultiBasic:
        if (in == In::kBasic && c == '\\' && i + 1 < text.size() &&
            static_cast<unsigned char>(text[i + 1]) >= 0x80) {
          refuse("a backslash before a non-ASCII character is no TOML escape");
        } else if (c == '\\' && i + 1 < text.size() && text[i + 1] != '\n') {
          if (static_cast<unsigned char>(text[i + 1]) < 0x80) {  // an escaped ASCII character
            ++i;
            ++column;
            out += text[i];
          }
        } else if (c == '"' && in == In::kBasic) {
          in = In::kCode;
        } else if (c == '"' && at(i + 1, '"') && at(i + 2, '"')) {
          copy_run('"');  // the closing delimiter (after up to two quotes of content)
          in = In::kCode;
        }
        break;
      case In::kLiteral:
        if (c == '\'') {
          rewrite_literal(true);
          in = In::kCode;
        }
        break;
      case In::kMultiLiteral:
        if (c == '\'' && at(i + 1, '\'') && at(i + 2, '\'')) {
          copy_run('\'');  // up to two quotes of content, then the delimiter
          rewrite_literal(true);
          in = In::kCode;
        }
        break;
    }
  }
  if (in == In::kLiteral || in == In::kMultiLiteral) rewrite_literal(false);  // unclosed
  return out;
}

toml::table ParseAsciiToml(std::string_view ascii_text, std::string_view source_name) {
  // The one call of toml::parse. A byte above 0x7F here is a defect of
  // AsciiTomlText, never input to toml++ (lib/plant_table.h).
  BOUNDCHECK_ASSERT(std::none_of(ascii_text.begin(), ascii_text.end(),
                                 [](char c) { return static_cast<unsigned char>(c) >= 0x80; }),
                    "a non-ASCII byte would reach toml++ (AsciiTomlText, lib/plant_table.h)");
  return toml::parse(ascii_text, source_name);
}

toml::table ParseTomlTable(const std::string& toml_text, const std::string& source_name) {
  RequirePlantTextSize(toml_text, source_name);
  const std::string text = AsciiTomlText(WithoutByteOrderMark(toml_text), source_name);
  RequireTomlWithinLimits(text, source_name);
  try {
    return ParseAsciiToml(text, source_name);
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}: malformed TOML at line {}, column {}: {}", source_name,
                                 e.source().begin.line, e.source().begin.column, e.description()));
  }
}

Problem ParsePlantToml(const std::string& toml_text, const std::string& source_name) {
  return ParsePlantTable(ParseTomlTable(toml_text, source_name), source_name);
}

Problem ParsePlantTable(const toml::table& root, const std::string& source_name) {
  if (root.empty())
    throw InputError(source_name +
                     ": the plant file is empty, but must have the tables [plant], [disturbance], "
                     "[controller], [bmsb] and [bound]");

  const Reader r(source_name);
  const Table top{&root, ""};
  r.CheckKnownKeys(top,
                   {"name", "plant", "disturbance", "controller", "bmsb", "bound", "simulation"});
  Problem p;
  ReadName(r, top, source_name, p);
  ReadPlant(r, top, p);
  ReadDisturbance(r, top, p);
  ReadController(r, top, p);
  CheckExponentiatedScales(r, top, p);
  ReadBmsb(r, top, p);
  ReadBound(r, top, p);
  ReadSimulation(r, top, p);
  p.source_path = "";
  return p;
}

std::string ReadPlantFileText(const std::string& path) {
  BoundedFile file = ReadBoundedRegularFile(path, kMaxPlantFileBytes);
  if (!file.problem) return std::move(file.text);
  std::string why;
  switch (*file.problem) {
    case FileProblem::kMissing: why = "it does not exist"; break;
    case FileProblem::kDirectory: why = "it is a directory"; break;
    // A device or a pipe (/dev/zero, a FIFO) would be read forever.
    case FileProblem::kNotRegular: why = "it is not a regular file"; break;
    case FileProblem::kCannotOpen: why = "it cannot be opened"; break;
    case FileProblem::kReadFailed: why = "reading it failed"; break;
    case FileProblem::kTooLarge:
    case FileProblem::kGrew:
      why = fmt::format("it has {} bytes, but a plant file has at most {} (docs/plant-file.md, \"Limits\")",
                        *file.problem == FileProblem::kTooLarge ? fmt::format("{}", file.size)
                                                                 : fmt::format("more than {}", kMaxPlantFileBytes),
                        kMaxPlantFileBytes);
      break;
  }
  throw InputError(path + ": cannot read the plant file: " + why);
}

Problem LoadPlantFile(const std::string& path) {
  // A JSON plant file goes through its front-end (lib/plant_source.h) to the same checks.
  const std::string text = ReadPlantFileText(path);
  Problem p = IsJsonPlantName(path) ? ParsePlantJson(text, path) : ParsePlantToml(text, path);
  p.source_path = path;
  return p;
}

}  // namespace boundcheck
