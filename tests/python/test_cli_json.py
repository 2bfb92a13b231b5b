"""The command's JSON outputs against their schemas (docs/schema/), --set
overrides, JSON plant files and `boundcheck sweep`."""
import csv
import io
import json
import os
import subprocess
import tomllib

import pytest

from conftest import BINARY, PLANTS, plant_path, run, run_json, validate

EXAMPLE = plant_path("example")
ALL_PLANTS = sorted(f[:-5] for f in os.listdir(PLANTS) if f.endswith(".toml"))


def non_finite_strings(j, path=""):
    """Paths of the strings "nan", "inf", "-inf" standing for numbers (not in non_finite)."""
    if isinstance(j, dict):
        return [p for k, v in j.items() if k != "non_finite" for p in non_finite_strings(v, f"{path}/{k}")]
    if isinstance(j, list):
        return [p for i, v in enumerate(j) for p in non_finite_strings(v, f"{path}/{i}")]
    return [path] if j in ("nan", "inf", "-inf", "+inf") else []


@pytest.mark.parametrize("name", ALL_PLANTS)
def test_bounds_json_of_every_plant_matches_its_schema(name, schemas):
    j = run_json("bounds", plant_path(name), "--json")
    validate(j, schemas["bounds"])
    assert (j["format"], j["version"]) == ("boundcheck.bounds", 1)


OPT_IN = {"/quantities/min_u_max_fixed_ratio": "--design",
          "/quantities/epsilon_min_sup_bound": "--design",
          "/bmsb/certified_alternative": "--certified-alternative"}


def at_pointer(j, pointer):
    for part in pointer.strip("/").split("/"):
        j = j[part]
    return j


def without_opt_in(j):
    """j without the values the opt-in flags add (and without what names them)."""
    j = json.loads(json.dumps(j))
    j["quantities"].pop("min_u_max_fixed_ratio")
    j["quantities"].pop("epsilon_min_sup_bound")
    j["bmsb"].pop("certified_alternative", None)
    j.pop("not_computed")
    j["notes"] = [n for n in j["notes"] if "not computed" not in n and "certified_alternative" not in n]
    # assump:large-sat-level's detail names the design query's answer when it fails.
    for a in j["assumptions"]:
        a["detail"] = a["detail"].split("; with C/u_max")[0]
    return j


@pytest.mark.parametrize("name", ["example", "paper-plant-2", "example-certified"])
def test_bounds_opt_in_parts_are_null_with_a_reason_unless_asked_and_equal_the_full_computation(
        name, schemas):
    """`bounds` computes the certified BMSB alternative and the design queries that are
    searches only with --certified-alternative / --design / --all: without them the keys
    stay, null, each named in not_computed; with them they are computed (--all equals
    both flags; the certify test above compares --all with results.json) and every
    other value is the same bits."""
    path = plant_path(name)
    default = run_json("bounds", path, "--json")
    full = run_json("bounds", path, "--json", "--all")
    both = run_json("bounds", path, "--json", "--certified-alternative", "--design")
    for j in (default, full, both):
        validate(j, schemas["bounds"])
    assert both == full
    assert full["not_computed"] == {}
    given = default["bmsb"]["source"] == "given" and "at_given" in default["bmsb"]
    expected = {p: f for p, f in OPT_IN.items() if given or f == "--design"}
    assert set(default["not_computed"]) == set(expected)
    for pointer, flag in expected.items():
        assert at_pointer(default, pointer) is None, pointer
        assert flag in default["not_computed"][pointer]
        only = run_json("bounds", path, "--json", flag)
        assert pointer not in only["not_computed"]
        assert at_pointer(only, pointer) == at_pointer(full, pointer), pointer
    assert any("not computed" in n for n in default["notes"])
    assert set(default["quantities"]) == set(full["quantities"])
    assert without_opt_in(default) == without_opt_in(full)
    table, _ = run("bounds", path)
    assert "not asked for" in table and "--design" in table
    if given:
        assert "--certified-alternative" in table
        assert full["bmsb"]["certified_alternative"]["T0"] > 0
    if name == "paper-plant-2":  # the design query answers there (quantities_test.cc)
        assert full["quantities"]["min_u_max_fixed_ratio"] == pytest.approx(16.3, abs=0.05)


def test_simulate_json_matches_its_schema(schemas):
    j = run_json("simulate", EXAMPLE, "--trials", "20", "--horizon", "100", "--json")
    validate(j, schemas["simulate"])
    assert (j["format"], j["version"]) == ("boundcheck.simulate", 1)


def test_check_json_has_null_for_non_finite_numbers_with_notes(schemas):
    j = run_json("check", EXAMPLE, "--claims", "lemma:sat-func-bound,lemma:unit-ball-error", "--scale", "0.2",
                 "--json")
    validate(j, schemas["check"])
    assert (j["format"], j["version"]) == ("boundcheck.check", 1)
    assert not non_finite_strings(j)
    # Deterministic checks have no p-values: null, named in non_finite and in notes.
    first = j["checks"][0]
    assert first["p_fail"] is None and first["non_finite"]["p_fail"] == "nan"
    assert any("checks[0]" in n and "p_fail is nan" in n for n in j["notes"])


def test_check_json_of_a_numerical_failure_matches_its_schema(schemas):
    """A check whose numerical method failed is exit 3 and says so in a typed key."""
    env = dict(os.environ, BOUNDCHECK_TEST_NUMERICAL_FAILURE="lemma:sat-func-bound")
    p = subprocess.run([BINARY, "check", EXAMPLE, "--claims", "lemma:sat-func-bound", "--scale", "0.2",
                        "--json"], capture_output=True, text=True, env=env)
    assert p.returncode == 3, p.stderr
    j = json.loads(p.stdout)
    validate(j, schemas["check"])
    assert j["checks"][0]["numerical_failure"] is True
    # Negative control: the key is typed, so a string there is refused.
    j["checks"][0]["numerical_failure"] = "yes"
    with pytest.raises(Exception):
        validate(j, schemas["check"])


def test_results_json_of_a_certify_matches_its_schema(tmp_path, schemas):
    out = tmp_path / "r"
    run("certify", EXAMPLE, "--out", str(out), "--trials", "20", "--horizon", "200", "--claims",
        "lemma:sat-func-bound", "--deterministic")
    with open(out / "results.json") as f:
        j = json.load(f)
    validate(j, schemas["results"])
    assert (j["format"], j["version"]) == ("boundcheck.results", 1)
    assert not non_finite_strings(j)


@pytest.mark.parametrize("command,extra", [
    ("simulate", ["--trials", "20", "--horizon", "100"]),
    ("check", ["--claims", "lemma:sat-func-bound,prop:estim-bound", "--scale", "0.05"]),
])
def test_merge_json_equals_the_unsharded_run_and_matches_its_schema(tmp_path, schemas, command, extra):
    """`merge --json` of shards (given out of order, with a --set override) prints the
    unsharded run's JSON, versioned and valid; only timing fields may differ."""
    args = [EXAMPLE, "--set", "controller.u_max=2.6", *extra]
    whole = run_json(command, *args, "--json")
    parts = []
    for k in (1, 2):
        part = tmp_path / f"part-{k}.h5"
        run(command, *args, "--shard", f"{k}/2", "--save", str(part))
        parts.append(str(part))
    merged = run_json("merge", parts[1], parts[0], "--json")
    validate(merged, schemas[command])
    assert (merged["format"], merged["version"]) == (f"boundcheck.{command}", 1)
    assert merged["overrides"] == ["controller.u_max=2.6"]
    timing = {"seconds", "steps_per_second", "threads", "isa"}  # isa: not kept in a shard file
    strip = lambda j: {k: v for k, v in j.items() if k not in timing}
    assert strip(merged) == strip(whole)


def test_committed_reports_match_the_results_schema(schemas):
    reports = os.path.join(os.path.dirname(PLANTS))
    found = 0
    for name in sorted(os.listdir(reports)):
        path = os.path.join(reports, name, "results.json")
        if os.path.exists(path):
            with open(path) as f:
                validate(json.load(f), schemas["results"])
            found += 1
    assert found >= 5


def test_a_schema_rejects_what_it_must():
    """Negative control: the schemas are not vacuous."""
    import jsonschema

    j = run_json("bounds", EXAMPLE, "--json")
    with open(os.path.join(os.path.dirname(PLANTS), "..", "docs", "schema", "bounds.schema.json")) as f:
        schema = json.load(f)
    for broken in ({**j, "version": 2}, {**j, "quantities": {**j["quantities"], "T0": "12"}},
                   {k: v for k, v in j.items() if k != "format"}):
        with pytest.raises(jsonschema.ValidationError):
            validate(broken, schema)


# ---------------------------------------------------------------- --set


def test_set_overrides_a_key_and_is_recorded():
    base = run_json("bounds", EXAMPLE, "--json")
    j = run_json("bounds", EXAMPLE, "--json", "--set", "controller.u_max=3", "--set",
                 "bound.delta=0.1")
    assert j["overrides"] == ["controller.u_max=3", "bound.delta=0.1"]
    assert j["delta"] == 0.1 and base["delta"] == 0.05
    assert j["quantities"]["assumption3_margin"] > base["quantities"]["assumption3_margin"]
    sim = run_json("simulate", EXAMPLE, "--trials", "5", "--horizon", "20", "--json", "--set",
                   "plant.x0=[2.0, 0.0]")
    assert sim["grid"][0]["median"] == 2.0 and sim["overrides"] == ["plant.x0=[2.0, 0.0]"]


def test_set_goes_through_the_plant_file_validation():
    _, err = run("bounds", EXAMPLE, "--set", "controller.excitation=2.5", expect=2)
    assert "key 'controller.excitation' is 2.5, but must be < controller.u_max = 2.48" in err
    _, err = run("bounds", EXAMPLE, "--set", "controller.umax=3", expect=2)
    assert "key 'controller.umax' is unknown" in err and "did you mean 'u_max'" in err
    _, err = run("bounds", EXAMPLE, "--set", "bmsb.k=2.0", expect=2)
    assert "key 'bmsb.k' is the float 2.0" in err
    _, err = run("check", EXAMPLE, "--set", "u_max", expect=2)
    assert "must be TABLE.KEY=VALUE" in err
    _, err = run("simulate", EXAMPLE, "--set", "disturbance.law=cauchy", expect=2)
    assert "key 'disturbance.law' is \"cauchy\"" in err


def test_certify_with_set_writes_the_plant_file_as_used(tmp_path):
    out = tmp_path / "r"
    run("certify", EXAMPLE, "--out", str(out), "--trials", "10", "--horizon", "100", "--no-checks",
        "--deterministic", "--set", "controller.u_max=3.0")
    with open(out / "plant.toml", "rb") as f:
        used = tomllib.load(f)
    assert used["controller"]["u_max"] == 3.0
    with open(out / "results.json") as f:
        results = json.load(f)
    assert results["settings"]["overrides"] == ["controller.u_max=3.0"]
    assert results["plant"]["u_max"] == 3.0
    with open(out / "report.md") as f:
        assert "--set controller.u_max=3.0" in f.read()
    # The plant file as used reproduces the run without --set.
    again = run_json("bounds", str(out / "plant.toml"), "--json", "--all")["quantities"]
    reported = results["bounds"]["quantities"]  # results.json rounds to 10 significant digits
    assert again.keys() == reported.keys()
    for key, value in again.items():
        if isinstance(value, float):
            assert reported[key] == pytest.approx(value, rel=1e-9), key
        else:
            assert reported[key] == value, key


# ---------------------------------------------------------------- JSON plant files


def write_json_plant(tmp_path, edit=None, name="example.json"):
    with open(EXAMPLE, "rb") as f:
        d = tomllib.load(f)
    if edit:
        edit(d)
    p = tmp_path / name
    p.write_text(json.dumps(d, indent=1))
    return str(p)


def test_json_plant_files_are_accepted_everywhere(tmp_path):
    path = write_json_plant(tmp_path)
    toml_bounds = run_json("bounds", EXAMPLE, "--json")
    json_bounds = run_json("bounds", path, "--json")
    assert {k: v for k, v in json_bounds.items() if k != "source"} == \
        {k: v for k, v in toml_bounds.items() if k != "source"}
    sim = ["--trials", "10", "--horizon", "50", "--json"]
    assert run_json("simulate", path, *sim)["grid"] == run_json("simulate", EXAMPLE, *sim)["grid"]
    chk = ["--claims", "lemma:sat-func-bound", "--scale", "0.2", "--json"]
    assert run_json("check", path, *chk)["checks"] == run_json("check", EXAMPLE, *chk)["checks"]
    out = tmp_path / "r"
    run("certify", path, "--out", str(out), "--trials", "10", "--horizon", "100", "--no-checks",
        "--deterministic")
    with open(out / "plant.toml", "rb") as f:
        assert tomllib.load(f)["controller"]["u_max"] == 2.48  # written as TOML


def test_json_plant_file_errors_name_the_key_in_toml_form(tmp_path):
    def bad_entry(d):
        d["plant"]["A"][1][0] = "x"

    _, err = run("bounds", write_json_plant(tmp_path, bad_entry), expect=2)
    assert "key 'plant.A[1][0]' is the string \"x\", but must be a number" in err

    def null_p(d):
        d["bmsb"]["p"] = None

    _, err = run("bounds", write_json_plant(tmp_path, null_p), expect=2)
    assert "key 'bmsb.p' is null" in err
    broken = tmp_path / "broken.json"
    broken.write_text('{"plant": {"A": [[1, 0],\n [0, 1]]},\n "x": }')
    _, err = run("bounds", str(broken), expect=2)
    assert "broken.json: malformed JSON at line 3, column" in err


# ---------------------------------------------------------------- sweep


def sweep_rows(*args):
    out, _ = run("sweep", EXAMPLE, *args)
    return list(csv.DictReader(io.StringIO(out)))


def test_sweep_rows_equal_bounds_with_set_at_each_point(schemas):
    args = ["--set", "controller.u_max=2.2:0.8:3.0", "--set", "bound.delta=0.05,0.1"]
    j = run_json("sweep", EXAMPLE, *args, "--json")
    validate(j, schemas["sweep"])
    rows = j["rows"]
    assert [(r["controller.u_max"], r["bound.delta"]) for r in rows] == \
        [(u, d) for u in (2.2, 3.0) for d in (0.05, 0.1)]
    assert j["columns"][:2] == ["controller.u_max", "bound.delta"]
    for row in rows:
        b = run_json("bounds", EXAMPLE, "--json", "--set", f"controller.u_max={row['controller.u_max']}",
                     "--set", f"bound.delta={row['bound.delta']}")
        for key in j["quantities"]:
            assert row[key] == b["quantities"][key], key
        assert row["theorem_applies"] == b["theorem_applies"]
    # Every number of `quantities` is a column by default.
    numbers = {k for k, v in b["quantities"].items() if isinstance(v, (int, float)) and not isinstance(v, bool)}
    assert numbers <= set(j["quantities"])
    # CSV: the same rows and numbers.
    table = sweep_rows(*args, "--csv")
    assert len(table) == len(rows)
    assert float(table[3]["T0"]) == rows[3]["T0"]


def test_sweep_keeps_failing_points_with_nulls_and_reason():
    rows = sweep_rows("--set", "controller.u_max=1.0,2.48,0.3", "--quantities", "epsilon,norm_A")
    assert list(rows[0].keys()) == ["controller.u_max", "epsilon", "norm_A", "theorem_applies", "reason"]
    small, ok, invalid = rows
    assert small["theorem_applies"] == "false" and small["epsilon"] == ""
    assert "assump:large-sat-level fails" in small["reason"] and small["norm_A"] != ""
    assert ok["theorem_applies"] == "true" and ok["epsilon"] != "" and ok["reason"] == ""
    # u_max = 0.3 is below controller.excitation = 0.4: an invalid point keeps its row.
    assert invalid["norm_A"] == "" and "key 'controller.excitation'" in invalid["reason"]


def test_sweep_rows_do_not_depend_on_threads():
    args = ["--set", "controller.u_max=2.0:0.5:3.0", "--quantities", "T0,bound_limit,epsilon", "--csv"]
    one, _ = run("sweep", EXAMPLE, *args, "--threads", "1")
    two, _ = run("sweep", EXAMPLE, *args, "--threads", "3")
    assert one == two and len(one.splitlines()) == 4


def test_sweep_integer_ranges_are_exact_past_two_to_the_53():
    # LO:STEP:HI of integers was computed in doubles: 2^53, 2^53, 2^53 + 2 (a seed lost, one
    # twice), and a range near 2^64 came out as -2^63 in the error.
    rows = sweep_rows("--set", "simulation.seed=9007199254740992:1:9007199254740994", "--quantities", "T0")
    assert [r["simulation.seed"] for r in rows] == ["9007199254740992", "9007199254740993",
                                                    "9007199254740994"]
    rows = sweep_rows("--set", "simulation.trials=-3:2:4", "--quantities", "T0")
    assert [r["simulation.trials"] for r in rows] == ["-3", "-1", "1", "3"]
    assert "simulation.trials" in rows[0]["reason"] and rows[2]["reason"] == ""
    _, err = run("sweep", EXAMPLE, "--set", "simulation.seed=18446744073709551613:1:18446744073709551615",
                 expect=2)
    assert "is 18446744073709551613, but must be" in err and "is -9223372036854775808" not in err
    _, err = run("sweep", EXAMPLE, "--set", "simulation.seed=0:1:100000", expect=2)
    assert "100001 values, but at most 100000" in err


def test_sweep_bad_input_exits_2():
    _, err = run("sweep", EXAMPLE, "--set", "controller.u_max=2:0:3", expect=2)
    assert "STEP is 0" in err
    _, err = run("sweep", EXAMPLE, "--set", "controller.u_max=2.5", "--quantities", "T_0", expect=2)
    assert "'T_0' is not a key" in err
    _, err = run("sweep", EXAMPLE, "--set", "controller.nope=1,2", expect=2)
    assert "key 'controller.nope' is unknown" in err
    run("sweep", EXAMPLE, "--set", "controller.u_max=2.5", "--plot", "a:b", expect=2)


def test_sweep_plot_draws_an_svg(tmp_path):
    svg = tmp_path / "fig.svg"
    run("sweep", EXAMPLE, "--set", "controller.u_max=2.4:0.6:3.0", "--set", "bound.delta=0.05,0.1",
        "--quantities", "bound_limit", "--plot", "controller.u_max:bound_limit", "--out", str(svg))
    text = svg.read_text()
    assert "<svg" in text and "bound.delta = 0.1" in text
    assert (tmp_path / "fig.dat").exists()
