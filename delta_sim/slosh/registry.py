"""The one list of slosh models: name, integer id, synonyms, capabilities, kernels.

Every list of model names in the package is derived from :data:`MODELS`: the choices of
``delta-sim fly --slosh`` and :func:`delta_sim.sim.simulate` (:func:`choices` ``"vehicle"``),
the campaign schema's ``models``, ``delta-sim tank-sim --model`` (``"tank_sim"``), the
harmonic-balance response models (``"response"``), the compiled kernels' integer ids and the
Monte Carlo report's model order and colours. ``tests/test_slosh_registry.py`` checks that
they agree and that a new entry here appears in every one of them.

One name means one model everywhere. ``bauer`` is the paper's improved Bauer model with split
radial / tangential damping (Eqs 22-27); it *is* Eq 20 when ``zeta_r == zeta_t`` (bit for
bit: tests/test_slosh_models.py). ``bauer_split`` is its synonym (campaign results written
with it stay readable); ``bauer_eq20`` forces Eq 20's single damping ``zeta_r`` in every
direction. The constant of each model is its name in capitals (:data:`BAUER` is the
improved model, :data:`BAUER_EQ20` Eq 20).

The ids are plain ints because compiled code dispatches on them (numba folds the module
constants into the code); they are part of the kernel interface and never change. Every model
is one branch of the same kernels of :mod:`delta_sim.slosh.models` (:data:`KERNELS`),
selected by its id; derivations in docs/models.md. A model with ``axial_rise`` also has a
closed-form branch in the vehicle's coupling (``affine_coefficients`` and ``axial_rate`` of
``delta_sim.dynamics.vehicle_rhs``, checked against these kernels by
tests/test_coupling_conservation.py). The kernels the coupling calls have ``*_with`` forms
that take the factors ``bauer_shared`` computes once per tank; the public kernels wrap them.
Adding a model: its entry and constant here, its branches in those kernels (their ``*_with``
forms) and in ``bauer_shared`` (which models get the Bauer factors); every list of names
follows.

This module imports nothing but the standard library, so the report and the schemas can read
it without compiling anything.
"""

from __future__ import annotations

from dataclasses import dataclass

#: The name meaning "no slosh model: all liquid is part of the rigid body" (vehicle flights
#: only; the compiled id is ``delta_sim.dynamics.vehicle_rhs.MODEL_NONE``).
NONE = "none"

#: Where a model may be used: a vehicle flight (``simulate``, ``fly``, campaigns), the
#: base-excited tank simulator (``tank-sim``), the harmonic-balance response analysis.
USES = ("vehicle", "tank_sim", "response")

#: The kernels every model implements, as one branch selected by its id (compiled functions
#: of :mod:`delta_sim.slosh.models`, which imports this module: named here, not imported).
KERNELS = ("slosh_accel", "slosh_axial", "slosh_energy", "slosh_tank_force", "model_stiffness")


@dataclass(frozen=True)
class SloshModel:
    """One slosh model of :mod:`delta_sim.slosh.models`."""

    name: str  #: canonical name (CLI, vehicle runs, campaign files, result tables)
    id: int  #: integer id the compiled kernels dispatch on (never changes)
    equations: str  #: where the paper (or docs/models.md) defines it
    synonyms: tuple[str, ...] = ()  #: other names accepted for it
    nonlinear: bool = False  #: nonlinear in the slosh state (amplitude-dependent)
    rotary: bool = False  #: can show the rotary (swirl) instability under planar forcing
    axial_rise: bool = False  #: the mass rises along x as it swings (paraboloid, sphere)
    #: damping parameters the kernels read: ("zeta_r",) one damping in every direction,
    #: ("zeta_r", "zeta_t") radial / tangential split (Eq 26)
    damping: tuple[str, ...] = ("zeta_r",)
    uses_alpha: bool = False  #: reads Bauer's nonlinear spring parameter alpha_s (Eq 20)
    uses: tuple[str, ...] = ("vehicle",)  #: subset of :data:`USES`
    #: order in which a report lets a nonlinear model speak for a campaign (0 first: the
    #: paper's improved model, Sec 5); None for the linear models
    report_rank: int | None = None

    @property
    def names(self) -> tuple[str, ...]:
        """The canonical name, then its synonyms."""
        return (self.name,) + self.synonyms


#: Every slosh model, in id order.
MODELS: tuple[SloshModel, ...] = (
    SloshModel("spring", 0, "Eq 7 (slosh part): linear spring-mass-damper",
               uses=("vehicle", "tank_sim")),
    SloshModel("pendulum", 1, "Eqs 1 and 5: linearised pendulum, p^2 = g/L, two axes",
               uses=("vehicle", "tank_sim")),
    SloshModel("spherical", 2, "Eq 8 (planar case), exact spherical pendulum L = g/omega^2, "
               "damping split as Eq 26", nonlinear=True, rotary=True, axial_rise=True,
               damping=("zeta_r", "zeta_t"), uses=("vehicle", "tank_sim", "response"),
               report_rank=2),
    # tank-sim offers "bauer" only: with zeta_t = zeta_r it is this model bit for bit.
    SloshModel("bauer_eq20", 3, "Eq 20: Bauer paraboloid, isotropic damping zeta_r",
               nonlinear=True, rotary=True, axial_rise=True, uses_alpha=True, report_rank=1),
    SloshModel("bauer", 4, "Eqs 22-27: improved Bauer model, split radial / tangential damping",
               synonyms=("bauer_split",), nonlinear=True, rotary=True, axial_rise=True,
               damping=("zeta_r", "zeta_t"), uses_alpha=True,
               uses=("vehicle", "tank_sim", "response"), report_rank=0),
)

# ---- integer ids: one constant per model, its name in capitals (compiled code reads these;
# tests/test_slosh_registry.py checks them against MODELS) --------------------------------
SPRING = 0
PENDULUM = 1
SPHERICAL = 2
BAUER_EQ20 = 3
BAUER = 4


def _check(models: tuple[SloshModel, ...]) -> None:
    """Raise if two entries share an id or a name, or an entry names an unknown use."""
    seen_ids: set[int] = set()
    seen_names: set[str] = {NONE}
    for m in models:
        if m.id in seen_ids or m.id < 0:
            raise ValueError(f"slosh model {m.name!r}: id {m.id} is negative or taken")
        seen_ids.add(m.id)
        for n in m.names:
            if n in seen_names:
                raise ValueError(f"slosh model name {n!r} is used twice")
            seen_names.add(n)
        bad = set(m.uses) - set(USES)
        if bad:
            raise ValueError(f"slosh model {m.name!r}: unknown uses {sorted(bad)}")


_check(MODELS)


def by_name(name: str) -> SloshModel:
    """The model a name (canonical or synonym) means; KeyError for an unknown name."""
    for m in MODELS:
        if name in m.names:
            return m
    raise KeyError(name)


def by_id(model_id: int) -> SloshModel:
    """The model of a compiled id; KeyError for an unknown id."""
    for m in MODELS:
        if m.id == model_id:
            return m
    raise KeyError(model_id)


def canonical(name: str) -> str:
    """The canonical name of ``name`` (itself for ``"none"`` and for names not in the registry)."""
    try:
        return by_name(name).name
    except KeyError:
        return name


def models_for(use: str) -> tuple[SloshModel, ...]:
    """The models valid for ``use`` (one of :data:`USES`), in id order."""
    if use not in USES:
        raise ValueError(f"use must be one of {', '.join(USES)}, got {use!r}")
    return tuple(m for m in MODELS if use in m.uses)


def model_ids(use: str | None = None) -> dict[str, int]:
    """Every accepted name (canonical and synonyms) -> id, for one use or for all models."""
    models = MODELS if use is None else models_for(use)
    return {n: m.id for m in models for n in m.names}


def choices(use: str) -> tuple[str, ...]:
    """The names a user may give for ``use``: canonical names and synonyms, and for a vehicle
    flight :data:`NONE` first."""
    names = tuple(model_ids(use))
    return (NONE,) + names if use == "vehicle" else names
