"""The JSON verdict: schema validity, strictness, determinism, exit-status precedence."""

from __future__ import annotations

import copy
import itertools
import json
from pathlib import Path

import jsonschema
import pytest

from ssmcheck.report import verdict as V

REPO = Path(__file__).resolve().parents[2]


def _validator():
    return jsonschema.Draft202012Validator(V.load_schema())


@pytest.mark.req("SSM-REQ-101")
def test_schema_is_valid_2020_12_and_package_copy_matches_repo():
    schema = V.load_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    assert schema["$schema"].endswith("2020-12/schema")
    repo_copy = (REPO / "schemas" / "verdict.schema.json").read_text(encoding="utf-8")
    assert json.loads(repo_copy) == schema


@pytest.mark.req("SSM-REQ-101")
def test_verdict_validates_and_carries_the_evidence(result_factory):
    r = result_factory(violate=[(40, 46)], unverifiable=[(100, 110)], inf_at=250)
    v = V.build_verdict([r], command=["ssmcheck", "verify", "run.mcap"])
    V.validate_verdict(v)
    rec = v["recordings"][0]
    assert rec["files"][0]["sha256"] == r.info.files[0].sha256
    assert rec["files"][0]["size"] == r.info.files[0].size
    assert rec["config_sha256"] == r.config.sha256()
    assert rec["config"] == json.loads(json.dumps(r.config.resolved()))
    assert rec["model"]["sha256"] == r.model_sha256
    assert rec["counts"] == r.counts()
    assert rec["worst_cycle"]["utilisation"] == "inf"
    assert rec["violations"][-1]["peak_utilisation"] == "inf"
    assert [i["n_cycles"] for i in rec["violations"]] == [6, 1]
    assert rec["unverifiable"][0]["reason"].startswith("stale joint state")
    assert rec["assumptions"] == r.assumptions
    assert v["exit_status"] == rec["exit_status"] == 1 and v["verdict"] == "VIOLATIONS FOUND"
    for key in (
        "ssmcheck",
        "numpy",
        "pinocchio",
        "mcap",
        "mcap-ros2-support",
        "rerun-sdk",
        "pandas",
        "scipy",
    ):
        assert v["dependencies"][key], key
    assert "generated_at" not in v


@pytest.mark.req("SSM-REQ-006")
def test_json_has_no_nan_and_writes_inf_as_string(result_factory, tmp_path):
    r = result_factory(violate=[(3, 4)], inf_at=20)
    path = tmp_path / "v.json"
    V.write_verdict(path, V.build_verdict([r]))
    text = path.read_text(encoding="utf-8")
    assert "NaN" not in text and "Infinity" not in text
    data = json.loads(text)  # strict parse
    assert data["recordings"][0]["worst_cycle"]["utilisation"] == "inf"
    _validator().validate(data)


@pytest.mark.parametrize(
    "path",
    [
        ("exit_status",),
        ("dependencies",),
        ("recordings", 0, "files", 0, "sha256"),
        ("recordings", 0, "counts", "ok"),
        ("recordings", 0, "config_sha256"),
        ("recordings", 0, "model", "sha256"),
        ("recordings", 0, "violations", 0, "peak_utilisation"),
        ("recordings", 0, "unverifiable", 0, "reason"),
        ("recordings", 0, "exit_status"),
        ("recordings", 0, "assumptions"),
        ("tool", "version"),
    ],
)
def test_a_verdict_with_a_field_removed_is_invalid(result_factory, path):
    v = json.loads(V.dumps(V.build_verdict([result_factory(violate=[(5, 9)], unverifiable=[(50, 60)])])))
    _validator().validate(v)
    broken = copy.deepcopy(v)
    node = broken
    for key in path[:-1]:
        node = node[key]
    del node[path[-1]]
    with pytest.raises(jsonschema.ValidationError):
        _validator().validate(broken)


def test_schema_rejects_unknown_fields_and_inconsistent_status(result_factory):
    v = json.loads(V.dumps(V.build_verdict([result_factory(hostile=False)])))
    _validator().validate(v)
    extra = copy.deepcopy(v)
    extra["recordings"][0]["compliant"] = True
    with pytest.raises(jsonschema.ValidationError):
        _validator().validate(extra)
    wrong = copy.deepcopy(v)
    wrong["verdict"] = "VIOLATIONS FOUND"  # exit status 0
    with pytest.raises(jsonschema.ValidationError):
        _validator().validate(wrong)
    hidden = json.loads(V.dumps(V.build_verdict([result_factory(unverifiable=[(10, 20)])])))
    hidden["recordings"][0]["exit_status"] = 0
    hidden["recordings"][0]["verdict"] = "COMPLIANT"
    with pytest.raises(jsonschema.ValidationError):  # compliant with unverifiable cycles
        _validator().validate(hidden)


@pytest.mark.req("SSM-REQ-102")
def test_byte_identical_for_identical_input(result_factory, tmp_path):
    a = V.dumps(V.build_verdict([result_factory(violate=[(5, 9)], seed=3)], command=["x"]))
    b = V.dumps(V.build_verdict([result_factory(violate=[(5, 9)], seed=3)], command=["x"]))
    assert a == b
    V.write_verdict(tmp_path / "a.json", json.loads(a))
    V.write_verdict(
        tmp_path / "b.json", V.build_verdict([result_factory(violate=[(5, 9)], seed=3)], command=["x"])
    )
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()
    keys = list(json.loads(a))
    assert keys == sorted(keys)


def test_include_time_adds_a_valid_timestamp(result_factory):
    v = V.build_verdict([result_factory(hostile=False)], include_time=True)
    assert v["generated_at"].endswith("Z")
    V.validate_verdict(v)


@pytest.mark.req("SSM-REQ-121")
def test_exit_status_precedence():
    assert V.combine_exit_status([]) == 0
    for perm in itertools.permutations([0, 1, 2, 3]):
        assert V.combine_exit_status(perm) == 2
    for perm in itertools.permutations([0, 1, 3]):
        assert V.combine_exit_status(perm) == 1
    assert V.combine_exit_status([0, 3, 0]) == 3
    assert V.combine_exit_status([0, 0]) == 0
    with pytest.raises(ValueError):
        V.combine_exit_status([0, 7])


@pytest.mark.req("SSM-REQ-103")
def test_overall_status_over_several_recordings(result_factory):
    ok = result_factory("ok.mcap", hostile=False)
    unv = result_factory("unv.mcap", unverifiable=[(10, 20)])
    bad = result_factory("bad.mcap", violate=[(10, 12)])
    dmg = result_factory("dmg.mcap", damage=True)
    assert V.build_verdict([ok])["exit_status"] == 0
    assert V.build_verdict([ok, unv])["exit_status"] == 3
    assert V.build_verdict([unv, bad, ok])["exit_status"] == 1
    v = V.build_verdict([ok, bad, dmg, unv])
    assert v["exit_status"] == 2 and v["verdict"] == "INPUT ERROR"
    assert [r["exit_status"] for r in v["recordings"]] == [0, 1, 2, 3]
    assert v["totals"]["cycles"] == sum(r["counts"]["cycles"] for r in v["recordings"])
    V.validate_verdict(v)


@pytest.mark.req("SSM-REQ-123")
def test_recording_status_is_never_laxer_than_its_evidence(result_factory):
    bad = result_factory(violate=[(10, 12)])
    bad.exit_status = 0  # an audit bug must not produce "compliant"
    assert V.recording_exit_status(bad) == 1
    unv = result_factory(unverifiable=[(10, 12)])
    unv.exit_status = 0
    assert V.recording_exit_status(unv) == 3
    empty = result_factory(n=0, hostile=False)
    assert V.recording_exit_status(empty) == 3
    V.validate_verdict(V.build_verdict([empty]))
    err = result_factory(hostile=False)
    err.error = "run.mcap: /joint_states: missing topic"
    assert V.recording_exit_status(err) == 2
    both = result_factory(violate=[(10, 12)], unverifiable=[(50, 60)])
    assert V.recording_exit_status(both) == 1


def test_productivity_summary(result_factory):
    rec = V.build_verdict([result_factory(hostile=False)])["recordings"][0]
    p = rec["productivity"]
    assert p["cycles"] == 300 and 0 < p["mean_speed_given_away"] <= 0.2 + 1e-9
    assert (
        V.build_verdict([result_factory(hostile=False, scaling=False)])["recordings"][0]["productivity"]
        is None
    )


def test_coverage_is_in_the_verdict_and_a_compliant_recording_has_none_unverified(result_factory):
    from ssmcheck.report.coverage import coverage

    res = result_factory(unverifiable=[(10, 20)])
    v = json.loads(V.dumps(V.build_verdict([res])))
    cov = v["recordings"][0]["coverage"]
    assert cov == coverage(res).as_json()
    # 10 unverifiable cycles at 30 Hz stand for 10/30 s; the span is 299/30 s
    assert cov["unverifiable_s"] == pytest.approx(10 / 30, abs=1e-9)
    assert cov["audited_s"] == pytest.approx(299 / 30, abs=1e-9)
    assert cov["verified_s"] + cov["unverifiable_s"] == pytest.approx(cov["audited_s"], abs=1e-9)
    ok = json.loads(V.dumps(V.build_verdict([result_factory(hostile=False)])))
    _validator().validate(ok)
    ok["recordings"][0]["coverage"]["unverifiable_s"] = 0.5
    with pytest.raises(jsonschema.ValidationError):  # exit 0 with time not verified
        _validator().validate(ok)


def test_report_id_follows_the_inputs(result_factory):
    import dataclasses

    a = V.build_verdict([result_factory(seed=1)])
    b = V.build_verdict([result_factory(seed=1)])
    assert a["report_id"] == b["report_id"] and a["report_id"].startswith("SSM-")
    other = result_factory(seed=1)
    f = other.info.files[0]
    other.info.files[0] = dataclasses.replace(f, sha256="0" * 64)
    assert V.build_verdict([other])["report_id"] != a["report_id"]
