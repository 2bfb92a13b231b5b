"""Shared fixtures of the Python tests (ctest runs them with pytest).

Environment (set by CMakeLists.txt): BOUNDCHECK_SOURCE_DIR (the repository),
BOUNDCHECK_BINARY (the built command), PYTHONPATH (the built module).
"""
import json
import os
import subprocess

import pytest

SOURCE_DIR = os.environ["BOUNDCHECK_SOURCE_DIR"]
BINARY = os.environ["BOUNDCHECK_BINARY"]
PLANTS = os.path.join(SOURCE_DIR, "reports", "plants")
SCHEMAS = os.path.join(SOURCE_DIR, "docs", "schema")


def plant_path(name):
    return os.path.join(PLANTS, name + ".toml")


def run(*args, expect=0):
    """Runs the command; returns (stdout, stderr). Fails on an unexpected exit code."""
    p = subprocess.run([BINARY, *args], capture_output=True, text=True)
    assert p.returncode == expect, f"{args}: exit {p.returncode}\n{p.stdout}\n{p.stderr}"
    return p.stdout, p.stderr


def run_json(*args, expect=0):
    out, _ = run(*args, expect=expect)
    return json.loads(out)


@pytest.fixture(scope="session")
def schemas():
    out = {}
    for kind in ("bounds", "simulate", "check", "results", "sweep"):
        with open(os.path.join(SCHEMAS, kind + ".schema.json")) as f:
            out[kind] = json.load(f)
    return out


def validate(document, schema):
    import jsonschema

    jsonschema.Draft202012Validator.check_schema(schema)
    jsonschema.Draft202012Validator(schema).validate(document)
