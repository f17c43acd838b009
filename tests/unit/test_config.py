"""The case schema: valid files resolve, every kind of bad input names the key path and what is allowed."""

from __future__ import annotations

import copy
import dataclasses

import pytest
import yaml

from tegap.config import case_from_dict, dump_case, is_uniform, load_case
from tegap.config.schema import Profile
from tegap.errors import CaseError

BASE = {
    "name": "t",
    "material": {
        "K": 1.0,
        "eta": 0.02,
        "relaxation": {"law": "hybrid", "lambda1": 10.0, "T0": 0.05},
        "meso": {"r_m": 1.0, "D": 1.0},
    },
    "drive": {"control": "rate", "value": 0.5},
    "time": {"t_end": 10.0},
}

GAP = {**copy.deepcopy(BASE), "gap": {"L": 100.0, "elements": 50}}


def _with(base: dict, path: str, value) -> dict:
    raw = copy.deepcopy(base)
    node = raw
    parts = path.split(".")
    for p in parts[:-1]:
        node = node.setdefault(p, {})
    if value is _DELETE:
        del node[parts[-1]]
    else:
        node[parts[-1]] = value
    return raw


_DELETE = object()


def test_minimal_case_resolves_with_defaults():
    case = case_from_dict(BASE)
    assert case.material.rho == 0.0
    assert case.material.meso.f == 1.0
    assert case.time.rtol == 1e-8
    assert case.output.times.count == 200
    assert case.solver == "auto"
    assert is_uniform(case)


def test_dump_round_trip_is_identical():
    raw = _with(
        GAP,
        "material.density",
        {
            "profile": {"type": "step", "y0": 80.0, "left": 1.0, "right": 0.0},
            "lambda1": {"law": "table", "values": {0.0: 12.0, 1.0: 8.0}},
        },
    )
    raw["sweep"] = {"drive.value": [10, 20]}
    case = case_from_dict(raw)
    again = case_from_dict(yaml.safe_load(dump_case(case, "9.9")))
    assert again == case


def test_table_profile_and_numeric_strings():
    raw = _with(GAP, "initial.T_m", {"type": "table", "y": [0, 50, 100], "value": [1, 0.5, 0]})
    raw = _with(raw, "time.rtol", "1e-6")  # YAML 1.1 reads 1e-6 as a string
    case = case_from_dict(raw)
    assert isinstance(case.initial.T_m, Profile)
    assert case.initial.T_m.values == (1.0, 0.5, 0.0)
    assert case.time.rtol == 1e-6
    assert not is_uniform(case)


def test_oscillation_sets_t_end_from_periods():
    raw = _with(
        BASE,
        "drive",
        {"control": "rate", "oscillation": {"amplitude": 1, "omega": 2.0, "periods": 10}},
    )
    raw = _with(raw, "time", {})
    case = case_from_dict(raw)
    assert case.time.t_end == pytest.approx(10 * 2 * 3.141592653589793 / 2.0)


# (description, base, key path, bad value, expected key path in the message, expected fragment)
BAD = [
    (
        "typo in a key",
        BASE,
        "material.relaxation.lamda1",
        3.0,
        "material.relaxation.lamda1",
        "did you mean 'lambda1'",
    ),
    ("negative modulus", BASE, "material.K", -1.0, "material.K", "> 0"),
    ("zero modulus", BASE, "material.K", 0, "material.K", "> 0"),
    ("NaN viscosity", BASE, "material.eta", float("nan"), "material.eta", "finite"),
    ("infinite r_m", BASE, "material.meso.r_m", float("inf"), "material.meso.r_m", "finite"),
    ("string for a number", BASE, "time.t_end", "long", "time.t_end", "finite number"),
    ("bool for a number", BASE, "material.K", True, "material.K", "finite number"),
    (
        "unknown law",
        BASE,
        "material.relaxation.law",
        "hybird",
        "material.relaxation.law",
        "did you mean 'hybrid'",
    ),
    (
        "law missing its parameter",
        BASE,
        "material.relaxation.T0",
        _DELETE,
        "material.relaxation.T0",
        "'hybrid' needs",
    ),
    (
        "parameter of another law",
        BASE,
        "material.relaxation.tau",
        1.0,
        "material.relaxation.tau",
        "not used by 'hybrid'",
    ),
    ("missing required section", BASE, "drive", _DELETE, "drive", "required key missing"),
    ("missing name", BASE, "name", _DELETE, "name", "required"),
    (
        "two drive kinds",
        BASE,
        "drive.protocol",
        [{"until": 1, "value": 1}],
        "drive",
        "exactly one of",
    ),
    (
        "protocol times not increasing",
        BASE,
        "drive",
        {"protocol": [{"until": 2, "value": 1}, {"until": 1, "value": 2}]},
        "drive.protocol[1].until",
        "increase",
    ),
    (
        "segment with value and ramp",
        BASE,
        "drive",
        {"protocol": [{"until": 1, "value": 1, "ramp_to": 2}]},
        "drive.protocol[0]",
        "exactly one of value, ramp_to",
    ),
    ("control typo", BASE, "drive.control", "strss", "drive.control", "did you mean 'stress'"),
    ("integer elements as float", GAP, "gap.elements", 2.5, "gap.elements", "integer"),
    ("zero elements", GAP, "gap.elements", 0, "gap.elements", "≥ 1"),
    ("order 3", GAP, "gap.order", 3, "gap.order", "≤ 2"),
    (
        "profile outside the gap",
        GAP,
        "material.density",
        {"profile": {"type": "step", "y0": 120.0, "left": 1, "right": 0}},
        "material.density.profile.y0",
        "outside the gap",
    ),
    (
        "profile without gap",
        BASE,
        "initial.T_m",
        {"type": "step", "y0": 1, "left": 1, "right": 0},
        "initial.T_m",
        "needs a gap",
    ),
    (
        "band y1 > y2",
        GAP,
        "initial.T_m",
        {"type": "band", "y1": 50, "y2": 10, "inside": 1, "outside": 0},
        "initial.T_m.y2",
        "y1 < y2",
    ),
    (
        "table y not increasing: the index and both neighbours",
        GAP,
        "initial.T_m",
        {"type": "table", "y": [0, 50, 40, 100], "value": [1, 0.5, 0.2, 0]},
        "initial.T_m.y[2]",
        "y[2] = 40 follows y[1] = 50",
    ),
    (
        "table lengths: both counted",
        GAP,
        "initial.T_m",
        {"type": "table", "y": [0, 50, 100], "value": [1, 0.5]},
        "initial.T_m.value",
        "3 y and 2 values given",
    ),
    (
        "discontinuous θ with D > 0",
        _with(GAP, "material.meso.D", 1.0),
        "gap.theta_space",
        "discontinuous",
        "gap.theta_space",
        "material.meso.D = 1 couples θ between elements",
    ),
    (
        "discontinuous θ with a chosen P1 mass",
        _with(_with(GAP, "material.meso.D", 0.0), "gap.theta_mass", "lumped"),
        "gap.theta_space",
        "discontinuous",
        "gap.theta_space",
        "mass of a continuous θ",
    ),
    ("a section at the wrong level", BASE, "meso", {"D": 0.0}, "meso", "'material.meso'"),
    ("a key one section too high", BASE, "material.D", 0.0, "material.D", "'material.meso.D'"),
    ("rtol ≥ 1", BASE, "time.rtol", 2.0, "time.rtol", "< 1"),
    (
        "output list after t_end",
        BASE,
        "output.times",
        {"list": [1, 20]},
        "output.times.list",
        "after time.t_end",
    ),
    (
        "two output kinds",
        BASE,
        "output.times",
        {"every": 1, "count": 5},
        "output.times",
        "exactly one of",
    ),
    ("gap run without viscosity", GAP, "material.eta", 0.0, "material.eta", "undetermined"),
    (
        "stress control without viscosity",
        _with(BASE, "drive.control", "stress"),
        "material.eta",
        0.0,
        "material.eta",
        "> 0",
    ),
    ("not a mapping", BASE, "material", [1, 2], "material", "must be a mapping"),
    (
        "quartic without K2",
        BASE,
        "material.elasticity",
        {"law": "quartic"},
        "material.elasticity.K2",
        "'quartic' needs",
    ),
    ("sweep not a list", BASE, "sweep", {"drive.value": 3}, "sweep.drive.value", "list"),
    (
        "forced uniform on a gap profile",
        _with(GAP, "initial.T_m", {"type": "step", "y0": 50, "left": 1, "right": 0}),
        "solver",
        "uniform",
        "solver",
        "initial.T_m.type: step",
    ),
    (
        "decay window reversed",
        GAP,
        "analysis.decay_length",
        {"window": [20, 5]},
        "analysis.decay_length.window",
        "start < end",
    ),
    (
        "threshold out of (0,1)",
        GAP,
        "analysis.band_width",
        {"threshold": 1.5},
        "analysis.band_width.threshold",
        "< 1",
    ),
]


@pytest.mark.parametrize(
    ("what", "base", "path", "value", "where", "fragment"), BAD, ids=[b[0] for b in BAD]
)
def test_bad_input_names_path_and_rule(what, base, path, value, where, fragment):
    raw = _with(base, path, value)
    with pytest.raises(CaseError) as err:
        case_from_dict(raw, source="case.yaml")
    msg = str(err.value)
    assert msg.startswith("case.yaml: ")
    assert where in msg, msg
    assert fragment in msg, msg


def test_override_uses_same_checks(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(BASE))
    assert load_case(path, ["material.K=5"]).material.K == 5.0
    with pytest.raises(CaseError, match=r"material\.Kk: unknown key.*did you mean 'K'"):
        load_case(path, ["material.Kk=5"])
    with pytest.raises(CaseError, match=r"key\.path=value"):
        load_case(path, ["material.K"])
    with pytest.raises(CaseError, match="not a mapping"):
        load_case(path, ["material.K.x=1"])


def test_yaml_syntax_error_has_line_and_column(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("name: x\nmaterial: {K: 1\n  eta: 2\n")
    with pytest.raises(CaseError, match=r"bad\.yaml: YAML syntax error at line \d+, column \d+"):
        load_case(path)


@pytest.mark.parametrize("content", ["", "- a\n- b\n", "just a string\n"])
def test_empty_or_non_mapping_file(tmp_path, content):
    path = tmp_path / "c.yaml"
    path.write_text(content)
    with pytest.raises(CaseError, match=r"c\.yaml"):
        load_case(path)


def test_missing_file():
    with pytest.raises(CaseError, match="no such file"):
        load_case("/nonexistent/case.yaml")


def test_case_is_frozen():
    case = case_from_dict(BASE)
    with pytest.raises(dataclasses.FrozenInstanceError):
        case.material.K = 2.0  # type: ignore[misc]


PROTOCOL = {
    **copy.deepcopy(BASE),
    "drive": {
        "control": "rate",
        "protocol": [{"until": 1.0, "value": 0.5}, {"until": 3.0, "value": -0.5}],
    },
}


def test_override_sets_a_list_item_by_the_path_messages_use(tmp_path):
    """QA 16 L2: messages name a protocol segment `drive.protocol[1].until`, and `--set` refused that
    path as an unknown key 'protocol[1]' ('did you mean protocol?')."""
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(PROTOCOL))
    case = load_case(path, ["drive.protocol[1].value=-0.25"])
    assert [g.value for g in case.drive.protocol] == [0.5, -0.25]
    case = load_case(path, ["drive.protocol[0]={until: 2.0, ramp_to: 1.0}"])
    assert (case.drive.protocol[0].until, case.drive.protocol[0].ramp_to) == (2.0, 1.0)
    with pytest.raises(CaseError, match=r"drive\.protocol\[2\]: no item 2 in a list of 2.*0 … 1"):
        load_case(path, ["drive.protocol[2].value=1"])
    with pytest.raises(CaseError, match=r"drive\.value\[0\]: an index \[i\] needs a list here"):
        load_case(path, ["drive.value[0]=1"])
    with pytest.raises(CaseError, match=r"drive\.protocol\[1\]\.valu: unknown key.*'value'"):
        load_case(path, ["drive.protocol[1].valu=1"])


def test_a_sweep_over_a_list_item(tmp_path):
    from tegap.sweep import sweep_points

    case = case_from_dict(PROTOCOL)
    points = sweep_points(case, PROTOCOL, params=["drive.protocol[1].value=-0.5,-0.4"])
    assert [p.case().drive.protocol[1].value for p in points] == [-0.5, -0.4]


@pytest.mark.parametrize(
    "path, value, allowed",
    [
        ("drive.value", "abc", "allowed: a finite number"),
        ("drive.value", float("nan"), "allowed: a finite number"),
        ("initial.eps_e", "abc", "allowed: a finite number, or a profile mapping"),
        ("gap.elements", "abc", "allowed: a whole number ≥ 1 and ≤ 1e+07"),
        ("gap.elements", 2.5, "allowed: a whole number ≥ 1 and ≤ 1e+07"),
    ],
)
def test_a_key_without_a_range_still_says_what_is_allowed(path, value, allowed):
    """QA 16 L1: INTERFACE.md's errors name what is allowed; keys without a range did not
    (`drive.value: must be a finite number; found nan`)."""
    with pytest.raises(CaseError) as err:
        case_from_dict(_with(GAP, path, value), source="case.yaml")
    assert allowed in str(err.value), str(err.value)
