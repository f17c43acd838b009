"""plot_run / plot_sweep draw non-empty PNGs for synthetic uniform, gap and sweep folders, written
with tegap's own writers."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.image import imread

from tegap.config import case_from_dict
from tegap.io import OutputObserver
from tegap.plots import plot_run, plot_sweep
from tegap.plots.common import paper_figure, title
from tegap.plots.gap import pick_frames
from tegap.results import GAP_COLUMNS, UNIFORM_COLUMNS, VTU_FIELDS, Final, Frame, RunMeta

MATERIAL = {
    "K": 1.0,
    "eta": 0.02,
    "relaxation": {"law": "constant", "tau": 1.0},
    "meso": {"r_m": 1.0},
    "corotational": True,
}


def assert_png(path):
    assert path.exists() and path.suffix == ".png"
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000
    img = imread(path)
    assert img.shape[0] > 200 and img.shape[1] > 200
    assert float(np.std(img[..., :3])) > 0.01  # something was drawn


def _finish(obs, final):
    obs.finish(Final(final=final, energy={"residual": 1e-9}, stats={"steps": 1}))


def write_uniform(tmp_path, raw_extra, solver="uniform", moduli=None):
    raw = {
        "name": "uni",
        "description": "start-up, paper Fig. 3b",
        "material": MATERIAL,
        "drive": {"value": 1.0},
        "time": {"t_end": 20.0},
    } | raw_extra
    case = case_from_dict(raw)
    obs = OutputObserver(tmp_path, case, "0.1.0")
    obs.start(RunMeta(case, solver, UNIFORM_COLUMNS))
    if solver == "flow_curve":
        for gd in np.geomspace(1e-3, 1e3, 25):
            gt = gd * 1.0
            eps = gt / (1 + (2 * gt) ** 2)
            s = {"t": 20.0, "gamma_dot": gd, "sigma": eps + 0.02 * gd, "eps_e": eps}
            obs.frame(Frame(t=20.0, scalars=s | {"eps_d": 2 * gt * eps, "T_m": gd}))
    else:
        omega = 1.0
        for t in np.linspace(0, 20.0, 201):
            gd = np.cos(omega * t) if "oscillation" in raw["drive"] else 1.0 / (1 + t)
            sig = np.sin(omega * t + 0.3) if "oscillation" in raw["drive"] else t * np.exp(-t / 3)
            s = {"t": t, "gamma_dot": gd, "sigma": sig, "eps_e": sig / 2, "eps_d": 0.1 * sig}
            obs.frame(Frame(t=float(t), scalars=s | {"T_m": abs(gd), "sigma_e": sig - 0.02 * gd}))
    if moduli:
        obs.summary_extra["analysis"] = {"moduli": moduli}
    _finish(obs, {"t": 20.0})
    return tmp_path


@pytest.mark.parametrize(
    ("extra", "solver", "main"),
    [
        ({}, "uniform", "rate.png"),
        ({"drive": {"control": "stress", "value": 0.5}}, "uniform", "stress.png"),
        (
            {"drive": {"oscillation": {"amplitude": 1.0, "omega": 1.0}}},
            "uniform",
            "oscillation.png",
        ),
        ({"flow_curve": {"rates": {"list": [0.1, 1.0]}}}, "flow_curve", "flow_curve.png"),
    ],
)
def test_uniform_figures(tmp_path, extra, solver, main):
    d = write_uniform(tmp_path, extra, solver, moduli={"G1": 0.8, "G2": 0.3})
    files = plot_run(d)
    names = sorted(f.name for f in files)
    assert main in names
    if solver != "flow_curve":
        assert "histories.png" in names
    for f in files:
        assert f.parent == d / "figures"
        assert_png(f)


def band_frame(t, n=41, L=10.0):
    y = np.linspace(0, L, n)
    w = 1.0 + 0.3 * t
    gd = 0.01 + np.exp(-(((L - y) / w) ** 2))  # a band at the moving wall widening in time
    v = 2 * np.concatenate([[0.0], np.cumsum(0.5 * (gd[1:] + gd[:-1]) * np.diff(y))])
    pd = dict.fromkeys(VTU_FIELDS, np.zeros(n)) | {
        "v": v,
        "gamma_dot": gd,
        "T_m": gd,
        "theta": gd**2,
        "eps_e": 0.2 * (1 - gd),
    }
    cd = {"gamma_dot": 0.5 * (gd[1:] + gd[:-1])}
    s = {
        "t": t,
        "wall_velocity": v[-1],
        "wall_stress": 0.5 + 0.1 * np.exp(-t),
        "apparent_rate": v[-1] / (2 * L),
        "eps_e_mean": 0.1,
        "T_m_mean": float(gd.mean()),
        "band_width": w,
        "energy_residual": 1e-9,
    }
    return Frame(t=t, scalars=s, y_nodes=y, point_data=pd, cell_data=cd)


def write_gap(tmp_path, vtu=True, times=None):
    case = case_from_dict(
        {
            "name": "band",
            "description": "shear band (paper Fig. 7)",
            "material": MATERIAL | {"corotational": False},
            "gap": {"L": 10.0, "elements": 40},
            "drive": {"value": 1.0},
            "time": {"t_end": 10.0},
            "output": {"vtu": vtu},
        }
    )
    obs = OutputObserver(tmp_path, case, "0.1.0")
    obs.start(RunMeta(case, "gap", GAP_COLUMNS))
    for t in np.linspace(0, 10, 21) if times is None else times:
        obs.frame(band_frame(float(t)))
    _finish(obs, {"t": 10.0})
    return obs


def test_gap_figures_from_vtu(tmp_path):
    write_gap(tmp_path)
    files = plot_run(tmp_path)
    assert sorted(f.name for f in files) == ["profiles.png", "space_time.png", "wall.png"]
    for f in files:
        assert_png(f)


def test_gap_log_times(tmp_path):
    write_gap(tmp_path, times=[0.0, *np.geomspace(1e-3, 10, 30)])
    files = plot_run(tmp_path)
    assert len(files) == 3
    for f in files:
        assert_png(f)


def test_gap_without_vtu_uses_given_frames(tmp_path):
    obs = write_gap(tmp_path, vtu=False)
    assert [f.name for f in plot_run(tmp_path)] == ["wall.png"]
    files = plot_run(tmp_path, frames=obs.frames)
    assert sorted(f.name for f in files) == ["profiles.png", "space_time.png", "wall.png"]


def test_pick_frames_spread():
    frames = [band_frame(float(t)) for t in np.linspace(0, 10, 50)]
    chosen = pick_frames(frames, 5)
    assert [f.t for f in chosen] == [frames[i].t for i in (0, 12, 24, 37, 49)]
    assert pick_frames(frames[:3], 5) == frames[:3]
    log_frames = [band_frame(float(t)) for t in (0.0, *np.geomspace(1e-3, 10, 40))]
    chosen = pick_frames(log_frames, 5)
    assert chosen[0].t == 0.0 and chosen[-1].t == 10.0 and 4 <= len(chosen) <= 5
    assert chosen[1].t < 0.01  # log-spaced picks, not only late times


def test_sweep_figures(tmp_path):
    lines = [
        "index,folder,drive.value,material.eta,status,reason,analysis.band_width.d,"
        "energy.residual,final.t,final.wall_stress,stats.steps"
    ]
    i = 0
    for eta in (0.01, 0.02):
        for V in (10, 20, 40, 80):
            status, reason = ("failed", '"diverged, at t = 3"') if i == 5 else ("ok", "")
            lines.append(
                f"{i},point_{i:03d},{V},{eta},{status},{reason},{V / 8 * (1 + eta)!r},"
                f"{1e-9 * V},100.0,{0.5 + eta * V},{100 + i}"
            )
            i += 1
    (tmp_path / "sweep.csv").write_text("\n".join(lines) + "\n")
    files = plot_sweep(tmp_path)
    assert sorted(f.name for f in files) == [
        "sweep_analysis.png",
        "sweep_energy.png",
        "sweep_final.png",
        "sweep_stats.png",
    ]
    for f in files:
        assert f.parent == tmp_path / "figures"
        assert_png(f)


def test_sweep_categorical_parameter(tmp_path):
    text = (
        "index,folder,material.relaxation.law,status,reason,final.sigma\n"
        "0,point_000,hybrid,ok,,1.5\n1,point_001,constant,ok,,0.5\n"
    )
    (tmp_path / "sweep.csv").write_text(text)
    files = plot_sweep(tmp_path)
    assert [f.name for f in files] == ["sweep_final.png"]
    assert_png(files[0])


def test_titles_name_the_paper_figure():
    assert paper_figure("Shear band width, Fig. 7a of the paper") == "Fig. 7a"
    assert paper_figure("Figure 12: creep") == "Figure 12"
    assert paper_figure("no figure here") is None
    assert paper_figure("Eq. (18)-(19): quartic energy") == "Eq. (18)-(19)"
    assert paper_figure("Fig. X / Eq. (60): moduli") == "Eq. (60)"
    assert (
        title({"description": "see Fig. 3"}, "x", "Flow curve") == "Flow curve — x (paper Fig. 3)"
    )
    assert title(None, "x", "Maps") == "Maps — x"


def test_failed_short_run_still_plots(tmp_path):
    case = case_from_dict(
        {"name": "short", "material": MATERIAL, "drive": {"value": 1.0}, "time": {"t_end": 1.0}}
    )
    obs = OutputObserver(tmp_path, case)
    obs.start(RunMeta(case, "uniform", UNIFORM_COLUMNS))
    obs.frame(Frame(t=0.0, scalars=dict.fromkeys(UNIFORM_COLUMNS, 0.0)))
    obs.fail(RuntimeError("diverged"))
    files = plot_run(tmp_path)
    assert sorted(f.name for f in files) == ["histories.png", "rate.png"]
    for f in files:
        assert f.stat().st_size > 5000


def test_nothing_to_plot(tmp_path):
    assert plot_run(tmp_path) == []
    assert not (tmp_path / "figures").exists()


def _band_point(d, eta):
    """A finished point folder of a hybrid rate-controlled gap sweep (case.yaml + history.csv)."""
    import yaml

    d.mkdir(parents=True)
    case = {
        "name": d.name,
        "material": {
            "K": 1.0,
            "eta": eta,
            "relaxation": {"law": "hybrid", "lambda1": 10.0, "T0": 0.05},
            "meso": {"r_m": 1.0, "D": 1.0, "f": 1.0},
        },
        "gap": {"L": 100.0, "elements": 50},
        "drive": {"control": "rate", "value": 10.0},
        "analysis": {"band_width": {"threshold": 0.5}},
    }
    (d / "case.yaml").write_text(yaml.safe_dump(case))
    (d / "history.csv").write_text("t,wall_stress\n0,0\n1,0.1\n")


@pytest.mark.parametrize(("etas", "drawn"), [((0.02, 0.02), True), ((0.01, 0.02), False)])
def test_fig7_sweep_only_when_its_reference_is_shared(tmp_path, etas, drawn):
    """sweep_fig7's S1 reference lines are computed from one point's L, K, η, λ₁, T₀, f: with η
    swept they would be drawn for the first η beside points of another (QA 6)."""
    from tegap.plots.paper import sweep_band

    rows = []
    for i, (V, eta) in enumerate(zip((10.0, 20.0), etas)):
        _band_point(tmp_path / f"point_{i:03d}", eta)
        rows.append(
            {
                "folder": f"point_{i:03d}",
                "status": "ok",
                "drive.value": str(V),
                "material.eta": str(eta),
                "analysis.band_width.d": str(V / 4),
                "analysis.band_width.gamma_dot_max": "1.0",
                "analysis.band_width.sigma": "0.12",
            }
        )
    files = sweep_band(tmp_path, ["drive.value", "material.eta"], rows)
    assert [f.name for f in files] == (["sweep_fig7.png"] if drawn else [])
    if drawn:
        assert_png(files[0])


def test_sweep_axis_labels_carry_the_units_of_what_they_show():
    """QA 13a: band rates, d_lever and every energy term were labelled '(dimensionless)'. A rate is
    1/time, a length is in L's units, an energy per wall area in K·L; only ratios are unitless."""
    from tegap.plots.sweep import _ylabel

    for col in ("gamma_dot_band", "gamma_dot_max", "gamma_dot_solid"):
        assert _ylabel(f"analysis.band_width.{col}").endswith("(1/time)")
    assert _ylabel("analysis.band_width.d_lever").endswith("(length units of L)")
    for col in (
        "E",
        "E_el",
        "E_m",
        "work_in",
        "dissipated_elastic",
        "dissipated_meso",
        "residual_abs",
    ):
        label = _ylabel(f"energy.{col}")
        assert "K·L" in label and "dimensionless" not in label
        assert _ylabel(f"energy.{col}", "uniform") == f"{col} (units of K: per volume)"  # QA 13b
    assert "dimensionless" in _ylabel("energy.residual")  # relative
    assert "dimensionless" in _ylabel("analysis.band_width.threshold")  # a fraction of max γ̇
    assert _ylabel("analysis.band_width.n_bands") == "n_bands (count)"


def test_density_runs_show_rho2_and_maps_end_at_the_record(tmp_path, monkeypatch):
    """QA 17 F9: a density run's figures never showed ρ₂ (or μ₂), and the space–time maps drew each
    frame as a band centred on its time: frames at 0, 1.097 and 3.608 gave an axis −0.5 … 4.9."""
    from tegap.plots import gap as gap_plots

    figs = []
    monkeypatch.setattr(gap_plots, "save", lambda fig, out: figs.append(fig) or out)
    times = (0.0, 1.097, 3.608)
    frames = []
    for t in times:
        f = band_frame(t)
        y = f.y_nodes
        f.point_data["rho2"] = 1.0 + 0.2 * np.tanh(y - 5.0 - 0.1 * t)
        f.point_data["mu2"] = 0.01 * y
        frames.append(f)
    gap_plots.plot_profiles(frames, None, "d", tmp_path / "p.png")
    labels = [ax.get_ylabel() for ax in figs[0].axes]
    assert any("ρ₂" in s for s in labels) and any("μ₂" in s for s in labels), labels
    gap_plots.plot_space_time(frames, None, "d", tmp_path / "s.png")
    maps = [ax for ax in figs[1].axes if ax.get_title().endswith("(y, t)")]
    assert [ax.get_title() for ax in maps] == ["γ̇(y, t)", "T_m(y, t)", "ρ₂(y, t)"]
    for ax in maps:
        assert ax.get_ylim() == pytest.approx((0.0, 3.608)) and ax.get_xlim() == pytest.approx(
            (0, 10)
        )
    # a run without a structure density keeps its two maps and four profiles
    figs.clear()
    plain = [band_frame(t) for t in times]
    gap_plots.plot_profiles(plain, None, "d", tmp_path / "p.png")
    gap_plots.plot_space_time(plain, None, "d", tmp_path / "s.png")
    assert len([a for a in figs[0].axes if a.get_ylabel() and a.get_label() != "<colorbar>"]) == 4
    assert len([a for a in figs[1].axes if a.get_title().endswith("(y, t)")]) == 2
