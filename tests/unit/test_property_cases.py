"""Property test: random valid cases run (exit 0) or fail cleanly (exit 3); random invalid cases exit 2
naming the key path. Never a traceback."""

from __future__ import annotations

import copy

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tegap.cli import main

LAWS = {
    "constant": st.fixed_dictionaries({"law": st.just("constant"), "tau": st.floats(0.05, 5.0)}),
    "power": st.fixed_dictionaries(
        {"law": st.just("power"), "n": st.floats(0.5, 2.0), "lambda": st.floats(0.5, 10.0)}
    ),
    "hybrid": st.fixed_dictionaries(
        {"law": st.just("hybrid"), "lambda1": st.floats(0.5, 20.0), "T0": st.floats(0.01, 1.0)}
    ),
}

valid_cases = st.fixed_dictionaries(
    {
        "name": st.just("prop"),
        "material": st.fixed_dictionaries(
            {
                "K": st.floats(0.1, 10.0),
                "eta": st.floats(0.01, 1.0),
                "corotational": st.booleans(),
                "relaxation": st.one_of(*LAWS.values()),
                "meso": st.fixed_dictionaries({"r_m": st.floats(0.1, 10.0)}),
            }
        ),
        "drive": st.one_of(
            st.fixed_dictionaries({"control": st.just("rate"), "value": st.floats(-2.0, 2.0)}),
            st.fixed_dictionaries({"control": st.just("stress"), "value": st.floats(0.0, 2.0)}),
            st.fixed_dictionaries(
                {
                    "control": st.just("rate"),
                    "protocol": st.just(
                        [{"until": 0.5, "value": 1.0}, {"until": 1.0, "value": -1.0}]
                    ),
                }
            ),
        ),
        "initial": st.fixed_dictionaries(
            {"T_m": st.floats(0.0, 2.0), "eps_e": st.floats(-0.1, 0.1)}
        ),
        "time": st.fixed_dictionaries(
            {"t_end": st.floats(0.1, 1.0), "rtol": st.just(1e-6), "atol": st.just(1e-9)}
        ),
        "output": st.just({"times": {"count": 3}, "plots": False}),
    }
)

# (mutation applied to a valid raw case, key path the message must name)
MUTATIONS = [
    (lambda r: r["material"].__setitem__("K", -1.0), "material.K"),
    (lambda r: r["material"].__setitem__("Kappa", 1.0), "material.Kappa"),
    (lambda r: r["material"]["meso"].__setitem__("r_m", float("nan")), "material.meso.r_m"),
    (lambda r: r["time"].__setitem__("t_end", "soon"), "time.t_end"),
    (lambda r: r["drive"].__setitem__("control", "strain"), "drive.control"),
    (
        lambda r: r["material"]["relaxation"].__setitem__("law", "maxwell"),
        "material.relaxation.law",
    ),
    (lambda r: r["output"]["times"].__setitem__("every", 0.1), "output.times"),
    (lambda r: r.__setitem__("solvr", "gap"), "solvr"),
    (lambda r: r["initial"].__setitem__("T_m", [1, 2]), "initial.T_m"),
    (lambda r: r["material"].__setitem__("corotational", "yes"), "material.corotational"),
]


@settings(
    max_examples=300,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(raw=valid_cases, mutate=st.one_of(st.none(), st.sampled_from(range(len(MUTATIONS)))))
def test_random_cases_never_traceback(raw, mutate, tmp_path_factory, capsys):
    raw = copy.deepcopy(raw)
    where = None
    if mutate is not None:
        fn, where = MUTATIONS[mutate]
        fn(raw)
    d = tmp_path_factory.mktemp("prop")
    path = d / "case.yaml"
    path.write_text(yaml.safe_dump(raw))
    code = main(["run", str(path), "--out", str(d / "out"), "--quiet", "--no-plots"])
    out = capsys.readouterr()
    assert "Traceback" not in out.err + out.out
    if mutate is None:
        assert code in (0, 3), out.err
        if code == 3:
            assert "run failed" in out.err
            assert (d / "out" / "summary.json").exists()
    else:
        assert code == 2, out.err
        assert where in out.err, out.err
        assert not (d / "out").exists()
