"""Crossing 1a, reading plant input: TOML plant files, JSON plant files and
`--set TABLE.KEY=VALUE` (lib/plant_file.cc, lib/plant_source.cc;
docs/plant-file.md, "Limits"). Issue 26, classes 3, 6, 8, 10, 12 as they
concern plant input.

Every hostile, truncated, oversized or forged input must end with exit 2 (bad
input), no signal and nothing written; a plant that is accepted must be the
plant that the report's plant.toml reads back to. No case asserts wording.
"""
import json
import os
import stat
import subprocess
import sys
import threading

import pytest

from conftest import (BAD_INPUT, FAST, OK, PLANTS, SMALL_PLANT, digest_tree, expect, run)

try:  # the plant as data (Python 3.11+); the suite then also derives the JSON plant
    import tomllib
except ImportError:  # pragma: no cover
    tomllib = None

# SMALL_PLANT as a JSON object (the same tables, keys and values).
SMALL_DICT = {
    "name": "small",
    "plant": {"A": [[0.5657, 0.5657], [-0.5657, 0.5657]], "B": [[0.5], [0.0]], "x0": [1.0, 1.0]},
    "disturbance": {"law": "gaussian", "covariance": [[0.01, 0.0], [0.0, 0.01]]},
    "controller": {"u_max": 2.48, "excitation": 0.4, "kappa": 2,
                   "excitation_law": "uniform-ball",
                   "A0": [[1.03, 1.64], [-0.97, -1.39]], "B0": [[1.15], [0.07]]},
    "bmsb": {"k": 2, "gamma_sb": 0.01, "p": 0.05},
    "bound": {"delta": 0.05, "epsilon": 5.98e-5},
    "simulation": {"trials": 16, "horizon": 100, "seed": 3},
}
SMALL_JSON = json.dumps(SMALL_DICT)

DEEP = 50000  # the nesting of issue 26's crashing 100 KB JSON plant


def write(folder, name, data):
    p = folder / name
    if isinstance(data, bytes):
        p.write_bytes(data)
    else:
        p.write_text(data)
    return p


def replace_once(text, old, new):
    assert text.count(old) == 1, old
    return text.replace(old, new)


def bad(*args, cwd):
    """`bounds ARGS` refused as bad input, nothing written in cwd."""
    before = digest_tree(cwd)
    expect(run("bounds", *args, cwd=cwd, timeout=60), BAD_INPUT)
    assert digest_tree(cwd) == before


def bounds_json(*args, cwd=None):
    r = expect(run("bounds", "--json", *args, cwd=cwd, timeout=120), OK)
    d = json.loads(r.stdout)
    for k in ("source", "overrides"):  # where the plant came from, not what it is
        d.pop(k, None)
    return d


# ------------------------------------------------------------------ JSON: hostile

@pytest.mark.parametrize("opening,closing", [("[", "]"), ('{"a":', "}")],
                         ids=["arrays", "objects"])
def test_json_nested_50000_deep_is_bad_input_not_a_crash(tmp_path, opening, closing):
    body = opening * DEEP + ("1" if opening != "[" else "") + closing * DEEP
    write(tmp_path, "deep.json", '{"plant": {"A": ' + body + "}}")
    bad("deep.json", cwd=tmp_path)


def test_json_nested_deep_in_the_python_module_raises_not_crashes(tmp_path):
    import boundcheck  # noqa: F401  (CMake builds it; a missing module fails, as in tests/python)
    write(tmp_path, "deep.json", '{"plant": {"A": ' + "[" * DEEP + "]" * DEEP + "}}")
    code = ("import boundcheck\n"
            "try:\n"
            "    boundcheck.load_plant('deep.json')\n"
            "except Exception:\n"
            "    raise SystemExit(2)\n")
    p = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                       timeout=60)
    assert p.returncode == 2, p.stderr[-2000:]


@pytest.mark.parametrize("shape", ["nested", "self-containing"])
def test_a_python_dict_nested_deep_raises_not_crashes(tmp_path, shape):
    import boundcheck  # noqa: F401  (CMake builds it; a missing module fails, as in tests/python)
    make = {"nested": "a = []\nfor _ in range(50000):\n    a = [a]\n",
            "self-containing": "a = []\na.append(a)\n"}[shape]
    code = ("import boundcheck\n" + make +
            "try:\n"
            "    boundcheck.load_plant({'plant': {'A': a}})\n"
            "except Exception:\n"
            "    raise SystemExit(2)\n")
    p = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                       timeout=60)
    assert p.returncode == 2, p.stderr[-2000:]


def test_a_python_dict_with_keys_that_read_the_same_raises(tmp_path):
    import boundcheck  # noqa: F401  (CMake builds it; a missing module fails, as in tests/python)
    code = ("import boundcheck, json\n"
            f"d = json.loads({SMALL_JSON!r})\n"
            "class Key:\n"
            "    def __str__(self):\n"
            "        return 'delta'\n"
            "d['bound'][Key()] = 0.9  # reads as a second 'delta'\n"
            "try:\n"
            "    boundcheck.load_plant(d)\n"
            "except ValueError:\n"
            "    raise SystemExit(2)\n")
    p = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                       timeout=60)
    assert p.returncode == 2, p.stderr[-2000:]


def test_json_duplicate_key_is_refused(tmp_path):
    text = replace_once(SMALL_JSON, '"u_max": 2.48', '"u_max": 2.48, "u_max": 3.0')
    write(tmp_path, "dup.json", text)
    bad("dup.json", cwd=tmp_path)


def test_json_duplicate_table_is_refused(tmp_path):
    text = replace_once(SMALL_JSON, '"bound": {', '"bound": {"delta": 0.1}, "bound": {')
    write(tmp_path, "dup.json", text)
    bad("dup.json", cwd=tmp_path)


@pytest.mark.parametrize("number", ["1e400", "-1e400", "1e-400", "0.1e-330"])
def test_json_number_beyond_a_double_is_bad_input(tmp_path, number):
    # u_max: overflow was exit 3 with a library text; B[1][0] (0 in the plant): underflow
    # was read as 0 and the plant accepted.
    text = replace_once(SMALL_JSON, "[[0.5], [0.0]]", "[[0.5], [" + number + "]]")
    write(tmp_path, "p.json", text)
    bad("p.json", cwd=tmp_path)
    write(tmp_path, "q.json", replace_once(SMALL_JSON, '"u_max": 2.48', '"u_max": ' + number))
    bad("q.json", cwd=tmp_path)


def test_json_integer_beyond_64_bits_is_bad_input(tmp_path):
    for i, n in enumerate(["18446744073709551616", "99999999999999999999999", "-9223372036854775809"]):
        write(tmp_path, f"p{i}.json", replace_once(SMALL_JSON, '"seed": 3', '"seed": ' + n))
        bad(f"p{i}.json", cwd=tmp_path)


@pytest.mark.parametrize("literal", ["NaN", "Infinity", "-Infinity", "nan", "inf"])
def test_json_nan_and_inf_literals_are_bad_input(tmp_path, literal):
    write(tmp_path, "p.json", replace_once(SMALL_JSON, '"u_max": 2.48', '"u_max": ' + literal))
    bad("p.json", cwd=tmp_path)


def test_a_bom_is_the_same_rule_for_toml_and_json(tmp_path):
    """docs/plant-file.md: one leading UTF-8 byte-order mark is ignored, in both formats."""
    bom = b"\xef\xbb\xbf"
    write(tmp_path, "bom.toml", bom + SMALL_PLANT.encode())
    write(tmp_path, "bom.json", bom + SMALL_JSON.encode())
    write(tmp_path, "plain.toml", SMALL_PLANT)
    codes = {name: run("bounds", "--json", name, cwd=tmp_path).returncode
             for name in ("bom.toml", "bom.json")}
    assert codes["bom.toml"] == codes["bom.json"] == OK, codes
    assert bounds_json("bom.toml", cwd=tmp_path) == bounds_json("plain.toml", cwd=tmp_path)
    # A second mark, or one later in the file, is no byte-order mark: refused in both.
    write(tmp_path, "bom2.toml", bom + bom + SMALL_PLANT.encode())
    write(tmp_path, "bom2.json", bom + bom + SMALL_JSON.encode())
    bad("bom2.toml", cwd=tmp_path)
    bad("bom2.json", cwd=tmp_path)


# ------------------------------------------------------------------ JSON: forged

def leaf_paths(d, prefix=()):
    for k, v in d.items():
        if isinstance(v, dict):
            yield from leaf_paths(v, prefix + (k,))
        else:
            yield prefix + (k,)


def wrong_types(value):
    """Values of every JSON type but the one `value` has (an int and a float count as numbers)."""
    out = ["../x", True, None, {"a": 1}, [], [[["deep"]]]]
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        out.append(2.5)
    if isinstance(value, list):
        out += [1.5, [["x"]], [[1.0, 2.0, 3.0]]]
    if isinstance(value, int) and not isinstance(value, bool):
        out.append(2.5)  # a float where an integer is expected
    return out


def test_json_plant_with_a_wrong_type_at_every_key_is_bad_input(tmp_path):
    cases = []
    for path in leaf_paths(SMALL_DICT):
        node = SMALL_DICT
        for k in path[:-1]:
            node = node[k]
        for wrong in wrong_types(node[path[-1]]):
            forged = json.loads(SMALL_JSON)
            target = forged
            for k in path[:-1]:
                target = target[k]
            target[path[-1]] = wrong
            cases.append(forged)
    # Every table replaced by a scalar, an array or null too.
    for table in SMALL_DICT:
        if isinstance(SMALL_DICT[table], dict):
            for wrong in [1, [1], None, "plant"]:
                forged = json.loads(SMALL_JSON)
                forged[table] = wrong
                cases.append(forged)
    before = digest_tree(tmp_path)
    for i, forged in enumerate(cases):
        name = f"forged{i}.json"
        write(tmp_path, name, json.dumps(forged))
        before[name] = digest_tree(tmp_path)[name]
        r = run("bounds", name, cwd=tmp_path, timeout=60)
        expect(r, BAD_INPUT)
    assert digest_tree(tmp_path) == before


# ------------------------------------------------------------------ TOML: hostile

@pytest.mark.parametrize("shape", ["dotted-key", "table-header", "array-of-tables", "arrays",
                                   "inline-tables", "inline-dotted"])
def test_toml_nested_50000_deep_is_bad_input_not_a_crash(tmp_path, shape):
    dotted = ".".join(["a"] * DEEP)
    extra = {
        "dotted-key": "\n[plant.x]\n" + dotted + " = 1\n",
        "table-header": "\n[" + dotted + "]\n",
        "array-of-tables": "\n[[" + dotted + "]]\n",
        "arrays": "\n[plant.x]\ny = " + "[" * DEEP + "]" * DEEP + "\n",
        "inline-tables": "\n[plant.x]\ny = " + "{a = " * 200 + "1" + "}" * 200 + "\n",
        "inline-dotted": "\n[plant.x]\ny = " + "{" + ".".join(["a"] * 300) + " = " * 1
                         + "{" + ".".join(["b"] * 300) + " = 1}}\n",
    }[shape]
    write(tmp_path, "deep.toml", SMALL_PLANT + extra)
    bad("deep.toml", cwd=tmp_path)


def test_toml_duplicate_keys_and_tables_are_refused(tmp_path):
    write(tmp_path, "k.toml", replace_once(SMALL_PLANT, "u_max = 2.48", "u_max = 2.48\nu_max = 3.0"))
    write(tmp_path, "t.toml", SMALL_PLANT + "\n[bound]\ndelta = 0.1\n")
    bad("k.toml", cwd=tmp_path)
    bad("t.toml", cwd=tmp_path)


@pytest.mark.parametrize("number", ["1e400", "-1e400", "1e-400", "0.1e-330",
                                    "99999999999999999999", "-9223372036854775809",
                                    "0xffffffffffffffffff", "nan", "inf", "-inf", "+nan"])
def test_toml_number_out_of_range_is_bad_input(tmp_path, number):
    write(tmp_path, "a.toml", replace_once(SMALL_PLANT, "[-0.5657, 0.5657]",
                                           "[-0.5657, " + number + "]"))
    bad("a.toml", cwd=tmp_path)
    write(tmp_path, "s.toml", replace_once(SMALL_PLANT, "seed = 3", "seed = " + number))
    bad("s.toml", cwd=tmp_path)


def test_a_fifo_is_refused_without_hanging(tmp_path):
    fifo = tmp_path / "plant.toml"
    os.mkfifo(fifo)
    # No writer ever opens it: a blocking open() would wait forever. (digest_tree
    # would block on it too: the folder is compared by its listing.)
    expect(run("bounds", "plant.toml", cwd=tmp_path, timeout=30), BAD_INPUT)
    os.rename(fifo, tmp_path / "plant.json")
    expect(run("bounds", "plant.json", cwd=tmp_path, timeout=30), BAD_INPUT)
    out = tmp_path / "report"
    expect(run("certify", "plant.json", *FAST, "--out", out, cwd=tmp_path, timeout=30), BAD_INPUT)
    assert os.listdir(tmp_path) == ["plant.json"]


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom", "/dev/null"])
def test_a_device_is_refused(tmp_path, device):
    if not os.path.exists(device):
        pytest.skip(device + " is absent")
    bad(device, cwd=tmp_path)


def test_a_symlink_to_a_device_is_refused(tmp_path):
    os.symlink("/dev/zero", tmp_path / "plant.toml")
    os.symlink("/dev/zero", tmp_path / "plant.json")
    bad("plant.toml", cwd=tmp_path)
    bad("plant.json", cwd=tmp_path)


# ------------------------------------------------------------------ oversized

def test_a_100_mb_file_is_refused_before_reading(tmp_path):
    for name in ("big.toml", "big.json"):
        with open(tmp_path / name, "wb") as f:  # sparse: 100 MB that cost no disk
            f.write(b" ")
            f.truncate(100 << 20)
        bad(name, cwd=tmp_path)


def test_a_file_past_the_size_limit_of_spaces_is_refused(tmp_path):
    # 17 MiB: above the documented 16 MiB (docs/plant-file.md, "Limits").
    spaces = b" " * (17 << 20)
    write(tmp_path, "s.toml", SMALL_PLANT.encode() + spaces)
    write(tmp_path, "s.json", SMALL_JSON.encode() + spaces)
    bad("s.toml", cwd=tmp_path)
    bad("s.json", cwd=tmp_path)


def test_huge_arrays_and_dimensions_are_bad_input(tmp_path):
    n = 300  # above kMaxDimension = 100
    big = [[0.0] * n for _ in range(n)]
    d = json.loads(SMALL_JSON)
    d["plant"]["A"] = big
    write(tmp_path, "a.json", json.dumps(d))
    bad("a.json", cwd=tmp_path)
    row = "[" + ", ".join(["0.5"] * 200000) + "]"  # one row of 200 000 entries, ~1 MB
    write(tmp_path, "b.toml", replace_once(SMALL_PLANT, "B  = [[0.5], [0.0]]",
                                           f"B  = [{row}, {row}]"))
    bad("b.toml", cwd=tmp_path)
    d = json.loads(SMALL_JSON)
    d["plant"]["x0"] = [1.0] * 500000
    write(tmp_path, "x.json", json.dumps(d))
    bad("x.json", cwd=tmp_path)


# ------------------------------------------------------------------ truncated

@pytest.mark.parametrize("table", ["plant", "disturbance", "controller", "bmsb", "bound"])
def test_a_plant_cut_in_the_middle_of_a_table_is_bad_input(tmp_path, table):
    # Cut after the table's first key's first few characters: a required key is then
    # missing, or the value is cut short (a file cut in [simulation] can be a valid plant).
    t_at = SMALL_PLANT.index("[" + table + "]") + len(table) + 6
    j_at = SMALL_JSON.index('"' + table + '"') + len(table) + 8
    write(tmp_path, "t.toml", SMALL_PLANT[:t_at])
    write(tmp_path, "j.json", SMALL_JSON[:j_at])
    bad("t.toml", cwd=tmp_path)
    bad("j.json", cwd=tmp_path)


# ------------------------------------------------------------------ --set

@pytest.mark.parametrize("value", [
    "0.05\n[bound.constants]\nc_T = 1",      # a table header riding on a newline (class 6)
    "0.05\nc_T = 1",                          # a key riding on a newline
    "0.05\r\n[bound.constants]\r\nc_T = 1",
    "0.05 # a comment",                       # a comment
    "0.05#x",
    "0.05\t# a comment",
    "0.05\x00",
    "0.05, epsilon = 1",
    "[bound.constants]",
])
def test_a_set_value_is_one_toml_value(tmp_path, small_plant, value):
    out = tmp_path / "report"
    before = digest_tree(tmp_path)
    if "\x00" in value:  # argv cannot carry a NUL: the sweep of values below covers bytes
        value = value.replace("\x00", "\x01")
    r = run("certify", small_plant.name, *FAST, "--out", out, "--set", "bound.delta=" + value,
            cwd=tmp_path)
    expect(r, BAD_INPUT)
    assert digest_tree(tmp_path) == before
    bad(small_plant.name, "--set", "bound.delta=" + value, cwd=tmp_path)


def test_a_set_table_value_merges_key_by_key(tmp_path, small_plant):
    """docs/plant-file.md: TABLE={...} sets the keys it names and keeps the others."""
    merged = bounds_json(small_plant.name, "--set", "bound={delta=0.05}", cwd=tmp_path)
    assert merged == bounds_json(small_plant.name, cwd=tmp_path)
    changed = bounds_json(small_plant.name, "--set", "bound={delta = 0.1}", cwd=tmp_path)
    assert changed == bounds_json(small_plant.name, "--set", "bound.delta=0.1", cwd=tmp_path)
    nested = bounds_json(small_plant.name, "--set", "bound={constants = {c_T = 5}}", cwd=tmp_path)
    assert nested == bounds_json(small_plant.name, "--set", "bound.constants.c_T=5", cwd=tmp_path)


@pytest.mark.parametrize("sets", [
    ["bound.delta=0.1", "bound.delta=0.2"],
    ["bound.delta=0.1", "bound={delta=0.2}"],
    ["bound={delta=0.1}", "bound={delta=0.2}"],
    ["bound.constants={c_T=2}", "bound.constants.c_T=3"],
    ["bound.constants.c_T=3", "bound.constants=5"],
])
def test_the_same_key_set_twice_is_refused(tmp_path, small_plant, sets):
    args = [a for s in sets for a in ("--set", s)]
    bad(small_plant.name, *args, cwd=tmp_path)
    out = tmp_path / "report"
    before = digest_tree(tmp_path)
    expect(run("certify", small_plant.name, *FAST, "--out", out, *args, cwd=tmp_path), BAD_INPUT)
    assert digest_tree(tmp_path) == before


def test_sweep_refuses_a_key_swept_twice(tmp_path, small_plant):
    before = digest_tree(tmp_path)
    r = run("sweep", small_plant.name, "--set", "bound.delta=0.1,0.2", "--set", "bound.delta=0.3",
            cwd=tmp_path, timeout=120)
    expect(r, BAD_INPUT)
    assert digest_tree(tmp_path) == before


def test_a_set_value_beyond_a_double_is_bad_input(tmp_path, small_plant):
    for v in ["1e400", "1e-400", "99999999999999999999", "nan", "inf"]:
        bad(small_plant.name, "--set", "controller.u_max=" + v, cwd=tmp_path)
        bad(small_plant.name, "--set", "simulation.seed=" + v, cwd=tmp_path)


def test_a_set_value_nested_deep_is_bad_input(tmp_path, small_plant):
    bad(small_plant.name, "--set", "plant.x0=" + "[" * 5000 + "]" * 5000, cwd=tmp_path)
    bad(small_plant.name, "--set", "plant.x0=" + "{a=" * 5000 + "1" + "}" * 5000, cwd=tmp_path)
    bad(small_plant.name, "--set", "plant.x0={" + ".".join(["a"] * 20000) + "=1}", cwd=tmp_path)


# ------------------------------------------------------------------ class 10

def test_the_default_epsilon_is_not_blamed_on_an_absent_key(tmp_path):
    """Without bound.epsilon, a refused default names no key 'bound.epsilon' the file lacks.

    u_max one ulp above the smallest u_max of assump:large-sat-level: epsilon_max is
    then ~1e-19 and lambda(epsilon_max / 2) rounds to 1, so the default is refused.
    """
    import math
    text = replace_once(SMALL_PLANT, "epsilon = 5.98e-5\n", "")
    write(tmp_path, "p.toml", text)
    d = bounds_json("--design", "p.toml", cwd=tmp_path)
    u = d["quantities"]["min_u_max_fixed_C"]
    refused = None
    for _ in range(8):
        u = math.nextafter(u, math.inf)
        write(tmp_path, "edge.toml", replace_once(text, "u_max = 2.48", "u_max = %r" % u))
        r = run("bounds", "edge.toml", cwd=tmp_path, timeout=60)
        assert not r.signalled, r
        if r.returncode == BAD_INPUT:
            refused = r
            break
    if refused is None:
        pytest.skip("no u_max near the edge of assump:large-sat-level refuses the default here")
    assert "key 'bound.epsilon' is" not in refused.stderr, refused


# ------------------------------------------------------------------ class 6: the plant that ran

def test_the_report_plant_toml_reads_back_to_the_plant_that_ran(tmp_path):
    write(tmp_path, "small.json", SMALL_JSON)
    sets = ["bound.epsilon=5.9812345678901234e-5", "controller.u_max=2.4800000000000004",
            "plant.x0=[1.0000000000000002, -0.1]", "bound.constants={c_T = 10.000000000000002}",
            "simulation.seed=9223372036854775807", "name=sm.all-x_1"]
    args = [a for s in sets for a in ("--set", s)]
    out = tmp_path / "report"
    expect(run("certify", "small.json", *FAST, "--out", out, *args, cwd=tmp_path), OK)
    written = out / "plant.toml"
    assert bounds_json(str(written)) == bounds_json("small.json", *args, cwd=tmp_path)
    if tomllib is not None:
        as_used = tomllib.loads(written.read_text())
        assert as_used["bound"]["epsilon"] == 5.9812345678901234e-5
        assert as_used["controller"]["u_max"] == 2.4800000000000004
        assert as_used["simulation"]["seed"] == 9223372036854775807
        assert as_used["name"] == "sm.all-x_1"
        assert as_used["bound"]["constants"] == {"c_T": 10.000000000000002}


@pytest.mark.parametrize("fmt", ["toml", "json"])
def test_a_plant_named_by_its_file_reads_back_with_that_name(tmp_path, fmt):
    """Without a name key the plant's name is the file's stem: plant.toml must keep it."""
    if fmt == "toml":
        write(tmp_path, "odd-name.toml", replace_once(SMALL_PLANT, 'name = "small"\n', ""))
    else:
        d = json.loads(SMALL_JSON)
        del d["name"]
        write(tmp_path, "odd-name.json", json.dumps(d))
    out = tmp_path / "report"
    expect(run("certify", "odd-name." + fmt, *FAST, "--out", out, cwd=tmp_path), OK)
    back = bounds_json(str(out / "plant.toml"))
    assert back["name"] == "odd-name"
    assert back == bounds_json("odd-name." + fmt, cwd=tmp_path)


def test_every_example_plant_reads_back_from_its_json_twin(tmp_path):
    if tomllib is None:
        pytest.skip("tomllib needs Python 3.11")
    for name in ("example.toml",):
        src = os.path.join(PLANTS, name)
        with open(src, "rb") as f:
            d = tomllib.load(f)
        write(tmp_path, "twin.json", json.dumps(d))
        assert bounds_json("twin.json", cwd=tmp_path) == bounds_json(src)


def test_json_plant_with_a_nul_byte_is_refused(tmp_path):
    """nlohmann's reader took a NUL for the end of the input: a valid plant, a NUL and
    anything after it (a second plant) was read as the first plant alone."""
    good = tmp_path / "good.json"
    good.write_text(SMALL_JSON)
    expect(run("bounds", good, "--json"), OK)
    hostile = tmp_path / "nul.json"
    hostile.write_bytes(SMALL_JSON.encode() + b"\0" + b'{"name": "other"}')
    expect(run("bounds", hostile, "--json"), BAD_INPUT)
    hostile.write_bytes(SMALL_JSON.encode().replace(b'"small"', b'"sm\0all"', 1))
    expect(run("bounds", hostile, "--json"), BAD_INPUT)
