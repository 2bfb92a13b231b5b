#pragma once
// The laws of the noises, one descriptor each: the disturbance W_t
// (assump:disturbance) and the excitation V_t (assump:exciting-noise; ERRATA F10:
// the paper fixes only |V_t| <= C, so the plant file says which law).
//
// One home per law. The tables kDisturbanceLaws and kExcitationLaws below are the
// only place a law's plant-file name and its properties are written:
//   - the plant file reader (lib/plant_file.cc) accepts exactly the names of the
//     tables ([disturbance] law, [controller] excitation_law) and asks the row
//     which parameters the law takes (dof, subgaussian_proxy);
//   - every consumer that computes with a law switches on the enum with no
//     `default:`, so that a new enumerator it does not handle is a -Wswitch error
//     (the build has -Werror=switch), and refuses a value outside the enum with an
//     InputError that names it (ToString gives "?"):
//       the simulator's draws       sim::NoiseDrawsOf (lib/sim/random_stream.h),
//                                   used by sim::Simulate, sim::BlockMap and
//                                   sim::ClosedLoop;
//       the moment constants        bounds::ComputeNoiseConstants (bounds/noise_constants.cc);
//       the drift checks' moments   checks::BuildDriftModel (checks/expectation_checks.cc);
//   - the BMSB certificate (bounds::BmsbPlantOf, bounds/bmsb.cc) accepts the laws
//     whose row says bmsb_certificate, and the report prints the row's name and,
//     where the row says so, its parameters (app/report/).
// Adding a law: docs/architecture.md, "A noise or excitation law".

#include <array>
#include <string>
#include <string_view>
#include <vector>

namespace boundcheck {

// Law of the disturbance W_t (assump:disturbance).
enum class DisturbanceLaw {
  kGaussian,  // N(0, Sigma_W): satisfies Assumption 1
  kStudentT,  // multivariate t with `dof` degrees of freedom, scaled to covariance
              // Sigma_W (dof > 2). NOT sub-Gaussian: outside Assumption 1, for
              // studying what happens when the theorem does not apply.
};

// Law of the excitation V_t (assump:exciting-noise).
enum class ExcitationLaw {
  kUniformBall,  // uniform on the closed Euclidean ball of radius C in R^m
                 // (m = 1: Uniform(-C, C), as in the paper's Section 5)
};

struct DisturbanceLawInfo {
  DisturbanceLaw law;
  const char* name;     // [disturbance] law = "name" (a plant-file contract) and ToString
  const char* display;  // in prose: "a Student-t law is not sub-Gaussian"
  // Sub-Gaussian (assump:disturbance holds). Only then may [disturbance]
  // subgaussian_proxy be given (the sigma^2 of ERRATA E4).
  bool sub_gaussian;
  // Takes [disturbance] dof (required, > 2); it must be absent for the others.
  bool has_dof;
  // bounds::CertifyBmsb handles it (docs/bmsb-certificate.md: W Gaussian).
  bool bmsb_certificate;
};

struct ExcitationLawInfo {
  ExcitationLaw law;
  const char* name;     // [controller] excitation_law = "name" and ToString
  const char* display;  // in prose
  bool bmsb_certificate;  // bounds::CertifyBmsb handles it (V uniform on a ball)
};

// Which method bounds/noise_constants.cc uses by default for the noise constants, and
// so which scale the reader admits (lib/plant_file.h): M_Vbar = ln E e^{|R_* V|}
// over kappa uniform m-balls has a deterministic quadrature for kappa = 1,
// m <= 3 (the sphere) or m = 1, kappa <= 3 (the cube), i.e. kappa m <= 3, and
// needs randomized QMC otherwise; M_Wbar = ln E e^{|Wbar|} has one for
// Sigma_Wbar of rank <= 3 (or isotropic: exact) and needs RQMC otherwise.
constexpr bool UniformImageHasQuadrature(int kappa, int m) {
  return (kappa == 1 && m <= 3) || (m == 1 && kappa <= 3);
}
constexpr bool GaussianNormHasQuadrature(int rank) { return rank <= 3; }

// In enum order (checked below).
inline constexpr std::array<DisturbanceLawInfo, 2> kDisturbanceLaws = {{
    {DisturbanceLaw::kGaussian, "gaussian", "Gaussian", true, false, true},
    {DisturbanceLaw::kStudentT, "student-t", "Student-t", false, true, false},
}};
inline constexpr std::array<ExcitationLawInfo, 1> kExcitationLaws = {{
    {ExcitationLaw::kUniformBall, "uniform-ball", "uniform on the ball of radius C", true},
}};
// [controller] excitation_law absent: the paper's Section 5 law.
inline constexpr ExcitationLaw kDefaultExcitationLaw = ExcitationLaw::kUniformBall;

namespace detail {
template <class Table>
constexpr bool InEnumOrder(const Table& table) {
  for (std::size_t i = 0; i < table.size(); ++i) {
    if (static_cast<std::size_t>(table[i].law) != i) return false;
  }
  return true;
}
}  // namespace detail
static_assert(detail::InEnumOrder(kDisturbanceLaws), "kDisturbanceLaws must follow the enum");
static_assert(detail::InEnumOrder(kExcitationLaws), "kExcitationLaws must follow the enum");

// The row of `law`; for a value outside the enum (only by a cast) a row named "?"
// with every property false, so that consumers refuse it.
const DisturbanceLawInfo& Describe(DisturbanceLaw law);
const ExcitationLawInfo& Describe(ExcitationLaw law);

// Describe(law).name: "gaussian", "student-t", "uniform-ball"; "?" outside the enum.
const char* ToString(DisturbanceLaw law);
const char* ToString(ExcitationLaw law);

// The plant-file names, in table order (what the reader accepts).
std::vector<std::string_view> DisturbanceLawNames();
std::vector<std::string_view> ExcitationLawNames();

// The names of the laws the BMSB certificate handles, joined by " or ".
std::string BmsbCertificateDisturbanceLaws();
std::string BmsbCertificateExcitationLaws();

}  // namespace boundcheck
