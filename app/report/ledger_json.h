#pragma once
// The JSON of the slack ledger (docs/ledger.md; ../shared/design/slack-ledger.md §4.3):
// `boundcheck ledger --json` prints LedgerJson, format "boundcheck.ledger" version 1
// (docs/schema/ledger.schema.json), and `certify --ledger` puts LedgerBody under the
// results.json key "ledger" (the same object without the plant and settings duplicates
// and without the envelope). Keys are sorted (nlohmann's objects), every non-finite number
// is null with its note (lib/json_output.h's VersionedJson, which both callers apply).
//
// Integers: T0, T0_half_delta and tau0_prime are exact JSON integers (unsigned 64-bit),
// null beyond 2^64 - 1 (tau0_prime_approx gives tau_0' as a double then), as in
// `bounds --json`.

#include <nlohmann/json.hpp>

#include "app/report/ledger.h"
#include "lib/problem.h"

namespace boundcheck::report {

// A chain state (bounds/counterfactual.h ChainState) under its JSON keys.
nlohmann::json ChainStateJson(const ledger::ChainState& state);

// Everything but "plant", "source", "overrides", "settings" and the envelope: "baseline",
// "factors", "links", "shapley", "chains", "graph", "confidence" and "notes" (the ledger's
// own notes and each link's; VersionedJson appends to them).
nlohmann::json LedgerBody(const ledger::LedgerResult& result);

// "settings" (design §4.3): tau_star, eps_policy, eps_fraction, alpha, alpha_split, trials,
// horizon, max_horizon, calibration_start, seed, chains, orders.
nlohmann::json LedgerSettingsJson(const ledger::LedgerResult& result);

// `ledger --json`: LedgerBody with "plant" (the name), "source", "overrides", "settings",
// inside VersionedJson("ledger", ...).
nlohmann::json LedgerJson(const Problem& problem, const ledger::LedgerResult& result);

}  // namespace boundcheck::report
