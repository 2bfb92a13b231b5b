#pragma once
// results.json of a certify report (docs/report.md lists its keys): every
// number of the report, machine-readable. This is the one place where it is
// built.

#include <nlohmann/json.hpp>
#include <vector>

#include "app/report/certify_run.h"
#include "app/report/report_figures.h"

namespace boundcheck::report {

nlohmann::json ResultsJson(const CertifyData& data, const std::vector<FigureOutcome>& figures);

}  // namespace boundcheck::report
