"""The case file as typed, frozen dataclasses (the one place raw YAML turns into values).

Every field carries its check in `metadata` (see `field_`): numbers are finite and in range, strings come
from a fixed set. `tegap.config.load` builds these classes from YAML and reports the first problem with
the file name, the key path, the value found and what is allowed. Raw dicts never travel past `config`.

Conventions (MODEL.md §1): γ̇ ≡ ½∂v/∂y; θ ≡ T_m²; a case without a `gap:` section is *uniform-form* and its
`drive.value` is the shear rate γ̇ (rate control) or the stress Σ (stress control); a case with `gap:` drives
the upper wall with a velocity V (rate) or a wall stress Σ (stress).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any


def field_(
    default: Any = dataclasses.MISSING,
    *,
    gt: float | None = None,
    ge: float | None = None,
    le: float | None = None,
    lt: float | None = None,
    choices: tuple[str, ...] | None = None,
    doc: str = "",
) -> Any:
    """A dataclass field with its validation rule (range or choices) and a one-line doc."""
    meta = {"gt": gt, "ge": ge, "le": le, "lt": lt, "choices": choices, "doc": doc}
    if isinstance(default, (list, dict, tuple)) and default != ():
        raise TypeError("mutable defaults are not allowed")
    if default is dataclasses.MISSING:
        return dataclasses.field(metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


# --------------------------------------------------------------------------------------- material

MAX_ELEMENTS = 10_000_000  # gap.elements, and the mesh after gap.refine (tegap.config.checks)
MAX_OUTPUT_TIMES = 10**6  # frames of one run (history rows; VTU files on the gap)


@dataclass(frozen=True)
class Relaxation:
    """Relaxation rate 1/τ(T_m), Eq. (9a), (11) (MODEL.md §2.5).

    constant: 1/τ = 1/tau · power: 1/τ = lambda·T_mⁿ · hybrid: 1/τ = λ₁T_m²/(T₀+T_m) ·
    herschel_bulkley: 1/τ = λ₁T_m[1+(T_m/T₀)ⁿ]. `theta_reg` smooths θ^p (p < 1) as θ·(θ+θ_reg)^(p−1) for laws
    whose derivative in θ is singular at θ = 0 (power with n < 2, herschel_bulkley); units of θ (rate²).
    Default (resolved by `tegap.config.solver_rules.resolve_defaults`): THETA_REG_UNIFORM on the ODE core,
    THETA_REG_GAP on the gap solver.
    """

    law: str = field_(choices=("constant", "power", "hybrid", "herschel_bulkley"))
    tau: float | None = field_(None, gt=0, doc="relaxation time τ (constant law)")
    n: float | None = field_(None, gt=0, doc="exponent (power, herschel_bulkley)")
    lambda_: float | None = field_(None, gt=0, doc="prefactor λ_n (power law; YAML key 'lambda')")
    lambda1: float | None = field_(None, gt=0, doc="prefactor λ₁ (hybrid, herschel_bulkley)")
    T0: float | None = field_(None, gt=0, doc="crossover meso-temperature T₀ (hybrid, HB)")
    theta_reg: float | None = field_(
        None,
        ge=0,
        doc="θ regularisation for singular derivatives (default 1e-60 uniform core, 1e-16 gap)",
    )


@dataclass(frozen=True)
class Elasticity:
    """Elastic energy, MODEL.md §2.3: linear K(ε²+ε_d²); quartic Eq. (19); aging Eq. (40)."""

    law: str = field_("linear", choices=("linear", "quartic", "aging"))
    K2: float | None = field_(None, gt=0, doc="quartic coefficient K₂ (K is K₁)")
    Delta: float | None = field_(None, ge=0, doc="aging: K = K₀[1 + Δ exp(−α T_m²/T₁²)]")
    alpha: float | None = field_(None, gt=0, doc="aging exponent α")
    T1: float | None = field_(None, gt=0, doc="aging meso-temperature scale T₁")


@dataclass(frozen=True)
class WallTm:
    """Meso-temperature wall conditions: None = zero flux (default), a number = prescribed T_m."""

    lower: float | None = field_(None, ge=0)
    upper: float | None = field_(None, ge=0)


@dataclass(frozen=True)
class Meso:
    """θ = T_m² dynamics, Eq. (6)/(8): ∂_tθ = D∂²θ − r_m(θ − f²γ̇²); aging Eq. (41) when T1 is set."""

    r_m: float = field_(gt=0, doc="relaxation rate r_m = 2β/A of θ")
    D: float = field_(0.0, ge=0, doc="diffusivity D = κ/A")
    f: float = field_(1.0, gt=0, doc="heating factor f (T_m = f|γ̇| in steady shear)")
    T1: float | None = field_(None, gt=0, doc="aging variant Eq. (41): r_m → r_m θ/(θ+T₁²)")
    wall_T_m: WallTm = WallTm()


@dataclass(frozen=True)
class Profile:
    """A prescribed profile in y (frozen ρ₂ or an initial field).

    uniform {value} · step {y0, left, right} · band {y1, y2, inside, outside} ·
    tanh {y0, left, right, width} · table {y: [...], value: [...]} (piecewise linear).
    """

    type: str = field_("uniform", choices=("uniform", "step", "band", "tanh", "table"))
    value: float | None = field_(None, doc="uniform value")
    y0: float | None = field_(None, doc="step/tanh position")
    left: float | None = field_(None, doc="value for y < y0")
    right: float | None = field_(None, doc="value for y > y0")
    y1: float | None = field_(None, doc="band start")
    y2: float | None = field_(None, doc="band end")
    inside: float | None = field_(None, doc="value in [y1, y2]")
    outside: float | None = field_(None, doc="value outside [y1, y2]")
    width: float | None = field_(None, gt=0, doc="tanh smoothing width")
    y: tuple[float, ...] | None = field_(None, doc="table positions (increasing)")
    values: tuple[float, ...] | None = field_(
        None, doc="table values (YAML key 'value' for tables)"
    )


@dataclass(frozen=True)
class DensityLaw:
    """How a material parameter depends on ρ₂: linear p·(1+slope(ρ₂−1)), exponential p·exp(slope(ρ₂−1)),
    or table {ρ₂: absolute value} interpolated linearly."""

    law: str = field_("linear", choices=("linear", "exponential", "table"))
    slope: float = field_(0.0)
    table: tuple[tuple[float, float], ...] | None = field_(
        None, doc="(ρ₂, value) pairs, YAML 'values'"
    )


@dataclass(frozen=True)
class W0:
    """Density free energy w₀(ρ₂): quadratic ½a(ρ₂−ρ̄)² or double well b(ρ₂−ρa)²(ρ₂−ρb)²."""

    type: str = field_("quadratic", choices=("quadratic", "double_well"))
    a: float = field_(1.0, ge=0)
    rho_bar: float = field_(1.0)
    b: float = field_(1.0, ge=0)
    rho_a: float = field_(0.5)
    rho_b: float = field_(1.5)


@dataclass(frozen=True)
class Density:
    """Structure density ρ₂ (MODEL.md §2.6): frozen profile, or mobile Onsager diffusion."""

    mode: str = field_("frozen", choices=("frozen", "mobile"))
    profile: Profile = Profile(type="uniform", value=1.0)
    K: DensityLaw = DensityLaw()
    lambda1: DensityLaw = DensityLaw()
    M: float = field_(0.0, ge=0, doc="mobility (mobile mode)")
    k_rho: float = field_(0.0, ge=0, doc="gradient energy ½k_ρ(∂ρ₂)² (mobile mode)")
    A_slope: float = field_(0.0, doc="A(ρ₂) = A·(1 + A_slope(ρ₂−1)) (mobile mode)")
    w0: W0 = W0()


@dataclass(frozen=True)
class Material:
    """TE material (MODEL.md §2): σ = σ^e + ηγ̇, Eq. (1)."""

    K: float = field_(gt=0, doc="elastic modulus K (K₁ for quartic, K₀ for aging)")
    eta: float = field_(ge=0, doc="viscosity η of Eq. (1)")
    relaxation: Relaxation = field_()
    meso: Meso = field_()
    rho: float = field_(0.0, ge=0, doc="mass density; 0 = quasi-static momentum")
    elasticity: Elasticity = Elasticity()
    corotational: bool = field_(False)
    strain_diffusion: float = field_(0.0, ge=0, doc="D_e of +D_e∂²ε")
    density: Density | None = field_(None)


# -------------------------------------------------------------------------------------------- gap
@dataclass(frozen=True)
class Refine:
    """Refine the mesh by `factor` in [y − width/2, y + width/2]."""

    y: float = field_()
    width: float = field_(gt=0)
    factor: int = field_(2, ge=1)


@dataclass(frozen=True)
class Gap:
    L: float = field_(gt=0, doc="gap width")
    elements: int = field_(200, ge=1, le=MAX_ELEMENTS)
    order: int = field_(1, ge=1, le=2)
    refine: tuple[Refine, ...] = ()
    grading: float = field_(
        1.0, ge=1e-8, le=1e8, doc="geometric ratio last/first element (1 = uniform)"
    )
    theta_mass: str = field_(
        "auto",
        choices=("auto", "consistent", "lumped"),
        doc="P1 θ mass/reaction: consistent (Gauss) or lumped (at the nodes, keeps θ ≥ 0); auto = "
        "lumped where the healing length sqrt(D/r_m) is below h/√6 (D = 0 included)",
    )
    theta_space: str = field_(
        "auto",
        choices=("auto", "continuous", "discontinuous"),
        doc="θ's space: continuous P_k, or discontinuous P_{k−1} as ε (θ local, D = 0: it jumps "
        "with γ̇); auto = discontinuous at P1 where D = 0, no wall T_m or theta_mass is given and "
        "ρ₂ is not mobile",
    )


# ------------------------------------------------------------------------------------------ drive
@dataclass(frozen=True)
class Segment:
    """One protocol piece: hold `value` until `until`, or ramp linearly to `ramp_to` by `until`."""

    until: float = field_()
    value: float | None = field_(None)
    ramp_to: float | None = field_(None)


@dataclass(frozen=True)
class Oscillation:
    """value(t) = mean + amplitude·cos(ω t + phase)."""

    amplitude: float = field_()
    omega: float = field_(gt=0)
    mean: float = field_(0.0)
    phase: float = field_(0.0)
    periods: float | None = field_(None, gt=0, doc="sets time.t_end = periods·2π/ω if t_end absent")


@dataclass(frozen=True)
class Drive:
    """What the upper wall does. Exactly one of value / protocol / oscillation."""

    control: str = field_("rate", choices=("rate", "stress"))
    value: float | None = field_(None)
    protocol: tuple[Segment, ...] | None = field_(None)
    oscillation: Oscillation | None = field_(None)
    initial_value: float | None = field_(None, doc="drive before t = 0 (ramps start from it)")
    wall_mass: float = field_(0.0, ge=0, doc="stress control: wall mass per area m_w")


# ---------------------------------------------------------------------------------------- initial
@dataclass(frozen=True)
class Perturbation:
    amplitude: float = field_(ge=0)
    seed: int = field_(0, ge=0)
    field: str = field_("T_m", choices=("T_m", "eps_e", "v"))
    relative: bool = field_(False, doc="amplitude relative to the field's value")


@dataclass(frozen=True)
class Initial:
    """Initial state: numbers (uniform) or profiles. `critical: true` starts in the steady state of the
    drive before t = 0 (Eq. (5) with T_m = f|γ̇|). A meso-temperature seed at the moving wall (S1 sweeps)
    is a `tanh` or `table` profile of T_m. Gap runs start with the homogeneous velocity of the drive before
    t = 0 (`drive.initial_value`, else the constant `drive.value`): a start from rest with inertia needs a
    protocol with `initial_value: 0`."""

    eps_e: float | Profile = 0.0
    eps_d: float | Profile = 0.0
    T_m: float | Profile = 0.0
    critical: bool = field_(False)
    perturbation: Perturbation | None = field_(None)


# ------------------------------------------------------------------------------------------- time
@dataclass(frozen=True)
class Time:
    t_end: float = field_(gt=0)
    rtol: float = field_(
        1e-8, ge=1e-15, lt=1, doc="below ~1e-15 the error test asks for less than round-off"
    )
    atol: float = field_(1e-12, gt=0)
    atol_theta: float | None = field_(
        None,
        gt=0,
        doc="absolute tolerance of θ = T_m² in θ's units (default: atol, which also serves ε)",
    )
    max_step: float | None = field_(None, gt=0)
    max_steps: int = field_(
        100000, ge=1, le=2**31 - 1, doc="max internal steps between two output times (a C int)"
    )
    max_order: int | None = field_(
        None, ge=1, le=5, doc="max BDF order (default: gap 3, uniform 5; BDF4/5 are not A-stable)"
    )


@dataclass(frozen=True)
class LogTimes:
    from_: float = field_(gt=0, doc="first output time (YAML key 'from')")
    count: int = field_(60, ge=2)


@dataclass(frozen=True)
class OutputTimes:
    """Exactly one of every / list / log / count. Every kind adds t = 0 and t_end: `count: N` is N equal
    intervals (N + 1 frames; the default 200), `log: {from, count: N}` N log-spaced times from `from` to
    t_end plus t = 0, `every: Δ` the multiples of Δ up to t_end."""

    every: float | None = field_(None, gt=0)
    list: tuple[float, ...] | None = field_(None)
    log: LogTimes | None = field_(None)
    count: int | None = field_(None, ge=1)


@dataclass(frozen=True)
class Output:
    times: OutputTimes = OutputTimes(count=200)
    vtu: bool = field_(True)
    plots: bool = field_(True)
    checkpoint: bool = field_(True, doc="gap runs: write a restart checkpoint at output times")


# --------------------------------------------------------------------------------------- analysis
@dataclass(frozen=True)
class BandWidth:
    threshold: float = field_(0.5, gt=0, lt=1, doc="fraction of max γ̇ that bounds the band")


@dataclass(frozen=True)
class DecayLength:
    field: str = field_("T_m", choices=("T_m", "theta", "gamma_dot"))
    side: str = field_("auto", choices=("auto", "lower", "upper"))
    window: tuple[float, float] | None = field_(
        None, doc="fit window, distances from the interface"
    )
    interface: float | None = field_(None, doc="interface position (default: the density step)")


@dataclass(frozen=True)
class Wave:
    field: str = field_("v", choices=("v", "eps_e"))
    periods: float = field_(2.0, gt=0, doc="last periods used for the lock-in")
    window: tuple[float, float] | None = field_(None, doc="y range of the fit")


@dataclass(frozen=True)
class Moduli:
    periods: float = field_(2.0, gt=0, doc="last periods used for the Fourier projection")


@dataclass(frozen=True)
class Analysis:
    band_width: BandWidth | None = field_(None)
    decay_length: DecayLength | None = field_(None)
    wave: Wave | None = field_(None)
    moduli: Moduli | None = field_(None)


# ------------------------------------------------------------------------------------- flow curve
@dataclass(frozen=True)
class FlowCurve:
    """A flow curve as a run mode: steady states over γ̇ (rate control, uniform)."""

    rates: OutputTimes = field_(doc="shear rates: {list}, {log: {from, count}} with `to`")
    to: float | None = field_(None, gt=0, doc="last rate for {log}")
    method: str = field_("steady", choices=("steady", "transient"))
    dwell: float | None = field_(None, gt=0, doc="transient: time at each rate")


@dataclass(frozen=True)
class Sweep:
    params: tuple[tuple[str, tuple[Any, ...]], ...] = ()
    zip: bool = field_(False)


# ------------------------------------------------------------------------------------------- case
@dataclass(frozen=True)
class Case:
    name: str = field_()
    material: Material = field_()
    drive: Drive = field_()
    time: Time = field_()
    description: str = field_("")
    solver: str = field_("auto", choices=("auto", "uniform", "gap"))
    gap: Gap | None = field_(None)
    initial: Initial = Initial()
    output: Output = Output()
    analysis: Analysis = Analysis()
    flow_curve: FlowCurve | None = field_(None)
    sweep: Sweep | None = field_(None)
    source: str | None = field_(None, doc="path of the YAML file (not a YAML key)")


# YAML spelling of fields whose Python name differs.
YAML_NAMES: dict[tuple[type, str], str] = {
    (Relaxation, "lambda_"): "lambda",
    (LogTimes, "from_"): "from",
    (DensityLaw, "table"): "values",
}


def is_finite_number(x: Any) -> bool:
    """A YAML number (not a bool) that is finite as a float: an integer beyond ±1.8e308 (YAML
    reads 1000…0 as an int of any size) is not."""
    if not isinstance(x, (int, float)) or isinstance(x, bool):
        return False
    try:
        return math.isfinite(float(x))
    except OverflowError:
        return False


PROFILE_VALUE_KEYS = ("value", "left", "right", "inside", "outside")


def profile_levels(p: Profile) -> list[tuple[str, float]]:
    """(key, value) of every level a profile takes (its extremes: every profile type interpolates
    between them)."""
    out = [(k, getattr(p, k)) for k in PROFILE_VALUE_KEYS if getattr(p, k) is not None]
    if p.values is not None:
        out += [(f"value[{i}]", v) for i, v in enumerate(p.values)]
    return out
