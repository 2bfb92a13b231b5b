#include "lib/noise_law.h"

namespace boundcheck {
namespace {

constexpr DisturbanceLawInfo kUnknownDisturbance{static_cast<DisturbanceLaw>(-1), "?", "?", false,
                                                 false, false};
constexpr ExcitationLawInfo kUnknownExcitation{static_cast<ExcitationLaw>(-1), "?", "?", false};

template <class Table>
std::vector<std::string_view> NamesOf(const Table& table) {
  std::vector<std::string_view> names;
  for (const auto& row : table) names.emplace_back(row.name);
  return names;
}

template <class Table>
std::string CertificateLaws(const Table& table) {
  std::string out;
  for (const auto& row : table) {
    if (!row.bmsb_certificate) continue;
    if (!out.empty()) out += " or ";
    out += row.name;
  }
  return out;
}

}  // namespace

const DisturbanceLawInfo& Describe(DisturbanceLaw law) {
  const auto i = static_cast<std::size_t>(law);
  return i < kDisturbanceLaws.size() ? kDisturbanceLaws[i] : kUnknownDisturbance;
}

const ExcitationLawInfo& Describe(ExcitationLaw law) {
  const auto i = static_cast<std::size_t>(law);
  return i < kExcitationLaws.size() ? kExcitationLaws[i] : kUnknownExcitation;
}

const char* ToString(DisturbanceLaw law) { return Describe(law).name; }
const char* ToString(ExcitationLaw law) { return Describe(law).name; }

std::vector<std::string_view> DisturbanceLawNames() { return NamesOf(kDisturbanceLaws); }
std::vector<std::string_view> ExcitationLawNames() { return NamesOf(kExcitationLaws); }

std::string BmsbCertificateDisturbanceLaws() { return CertificateLaws(kDisturbanceLaws); }
std::string BmsbCertificateExcitationLaws() { return CertificateLaws(kExcitationLaws); }

}  // namespace boundcheck
