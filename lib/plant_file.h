#pragma once
// Reading and validating plant files (TOML 1.0, read with toml++). The keys are
// a contract; docs/plant-file.md documents every one of them (type, default,
// constraint) and the order in which problems are found.
//
// Required tables: [plant], [disturbance], [controller], [bmsb], [bound].
// Optional: `name` (default: the file stem), [bound.constants] and
// [simulation] (every key defaulted), controller.kappa (default: the
// controllability index of (A, B)), controller.excitation_law ("uniform-ball"),
// bound.epsilon (absent), and bmsb.k / gamma_sb / p when bmsb.certify = true.
//
// Errors: the first problem throws InputError and nothing is returned. Every
// problem with a key has the one shape
//   "<file>: key '<table.key>' is <found>, but must be <expected>"
// e.g. "plant.toml: key 'controller.excitation' is 2.5, but must be
// < controller.u_max = 2.48"; array entries are named 'plant.A[1][0]'
// (0-based, row first); unknown keys name the nearest known key
// ("... (did you mean 'u_max'?)"); a number no double or 64-bit integer holds
// reads "<file>: key 'controller.u_max' is 1e400, but must be 0 or of magnitude
// in [1e-100, 1e+100] (...)". Whole-file problems read
//   "<file>: cannot read the plant file: <reason>" (it does not exist, it is a
//     directory, it is not a regular file, it has N bytes, but a plant file has
//     at most kMaxPlantFileBytes, ...),
//   "<file>: the plant file is empty, but must have the tables ...",
//   "<file>: malformed TOML at line L, column C: <toml++ description>" (also:
//     "the nesting ... is N deep, but must be at most 64 deep").
//
// Domain checks only: the theorem's assumptions (assump:reachable's ||A|| <= 1
// and kappa-step reachability, assump:large-sat-level, ...) are not checked
// here; bounds:: reports them with margins.

#include <cstddef>
#include <string>
#include <string_view>

#include "lib/problem.h"

namespace boundcheck {

// `name` names the default report folder (reports/<name>/) and appears in
// figure titles and report text, so it is restricted to a safe set: 1 to
// kMaxNameLength letters, digits, '.', '_' or '-', not starting with '.'
// (so never "", ".", ".." or a hidden file, never a path, a quote, a
// backquote or a shell/gnuplot metacharacter).
inline constexpr std::size_t kMaxNameLength = 100;
bool IsSafePlantName(std::string_view name);

// Every number of a plant file is 0 or of magnitude in [kMinMagnitude,
// kMaxMagnitude]: beyond, the paper's constants (products of norms, powers,
// logarithms of tiny probabilities) under- or overflow in double precision
// and no bound is meaningful (docs/plant-file.md, "Admissible ranges").
inline constexpr double kMinMagnitude = 1e-100;
inline constexpr double kMaxMagnitude = 1e100;
// The largest state dimension n (rows of plant.A) and input dimension m
// (columns of plant.B): `bounds` grows like n^3 per certificate and takes
// about a minute at n = 100 (docs/plant-file.md).
inline constexpr int kMaxDimension = 100;
// The scale of the excitation's image, C sum_{i<kappa} ||A^i B|| (an upper
// bound on |Vbar_tau| = |R_* V|): M_Vbar = ln E e^{|Vbar|} exponentiates it,
// and its integrand is then one peak ~1/scale wide, which the deterministic
// quadrature (kappa m <= 3) resolves up to kMaxExcitationReach and the
// randomized QMC of kappa m > 3 only up to kMaxExcitationReachRqmc. Beyond,
// the reader refuses the file (docs/plant-file.md, "Admissible ranges").
inline constexpr double kMaxExcitationReach = 1e13;
inline constexpr double kMaxExcitationReachRqmc = 1e3;
// Likewise the noise for n > 3, where M_Wbar = ln E e^{|Wbar|} is computed by
// randomized QMC: the largest eigenvalue of Sigma_Wbar = sum_{i<kappa} A^i
// Sigma_W A^i^T is at most kMaxSubsampledNoiseVariance.
inline constexpr double kMaxSubsampledNoiseVariance = 1e6;

// Limits of every plant-input reader (TOML and JSON plant files, the tables of
// the Python module, --set values), checked before anything is allocated or
// recursed into (docs/plant-file.md, "Limits"): a plant file has at most
// kMaxPlantFileBytes bytes (a 100 x 100 plant with 17 digits an entry has
// ~0.5 MB) and its tables, dotted keys, arrays and inline tables nest at most
// kMaxPlantNesting deep (a plant file needs 4: the root, [plant], A, a row).
inline constexpr std::size_t kMaxPlantFileBytes = std::size_t{16} << 20;
inline constexpr int kMaxPlantNesting = 64;

// The default `name`: the stem of `source_name` ("dir/foo.toml" -> "foo"),
// with every character outside the safe set replaced by '_', leading '.'
// dropped and cut to kMaxNameLength; "plant" when nothing is left.
std::string DefaultPlantName(const std::string& source_name);

// `text` for an error message: printable ASCII as is, any other byte as
// \xNN (no terminal control sequence reaches the user's screen), cut to
// `max_chars` characters with "..." appended.
std::string PrintableText(std::string_view text, std::size_t max_chars = 120);

// Parses and validates the plant file at `path` (messages name it as given):
// TOML, or JSON when the name ends in ".json" (lib/plant_source.h: the same
// tables, keys and messages). Only a regular file is read (a FIFO, a device or a
// directory is refused without opening it for long), and at most
// kMaxPlantFileBytes of it. One leading UTF-8 byte-order mark is ignored, in
// both formats. Problem::source_path = path. Throws InputError; nothing is
// written anywhere. Overrides (--set): ReadPlantSource.
Problem LoadPlantFile(const std::string& path);

// Same, from TOML text; `source_name` stands for the file name in messages and
// gives the default `name` (its stem). Problem::source_path is "".
Problem ParsePlantToml(const std::string& toml_text, const std::string& source_name);

}  // namespace boundcheck
