"""Load and validate a vehicle file; the :class:`Vehicle` the simulator takes.

``load_vehicle(path)`` reads YAML; ``Vehicle.from_mapping(mapping)`` validates a raw mapping
(a Monte Carlo perturbs the raw mapping by dotted path, e.g. ``"tanks.lox.zeta_r"``, and
calls it again). Every validation failure is an :class:`~delta_sim.errors.InputError` whose
field is the YAML path of the offending value.
"""

from __future__ import annotations

import copy
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from delta_sim.errors import InputError, parse_yaml, read_text_file
from delta_sim.vehicle.schema import VehicleModel

#: libyaml's parser with PyYAML's safe constructor and resolver where PyYAML was built with
#: it (the same mappings, tests/test_vehicle_schema.py; ~25 ms less of a warm ``fly``), else
#: the pure-Python SafeLoader
_SAFE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)

_LEADING_FIELD = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*): (.*)$", re.S)


def _path(loc: tuple) -> str:
    parts = []
    for p in loc:
        if isinstance(p, int):
            parts.append(f"[{p}]")
        else:
            # pydantic adds union-member / discriminator tags to the location: drop them
            if p in ("gravity_turn", "table", "float", "literal['smooth_wall']", "pitch", "upfg") or "[" in str(p):
                continue
            parts.append(("." if parts else "") + str(p))
    return "".join(parts) or "<root>"


def _first_error(exc: ValidationError, source: str) -> InputError:
    errs = exc.errors()
    # a union of number | "smooth_wall" reports one error per member: keep the most useful
    err = errs[0]
    for e in errs:
        if e["type"] not in ("literal_error",):
            err = e
            break
    loc = err["loc"]
    msg = err["msg"]
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
    m = _LEADING_FIELD.match(msg)
    path = _path(loc)
    if m and err["type"] == "value_error":
        path = f"{path}.{m.group(1)}" if path != "<root>" else m.group(1)
        msg = m.group(2)
    if path.rsplit(".", 1)[-1] in ("zeta_r", "zeta_t") and err["type"] in ("float_parsing", "float_type",
                                                                          "literal_error"):
        msg = f"must be a damping ratio in [0, 1) or 'smooth_wall' (Eqs 28-29), got {err.get('input')!r}"
        errs = [err]
    elif err["type"] == "extra_forbidden":
        msg = "unknown key (check its spelling and unit suffix, see docs/vehicle.md)"
    elif err["type"] == "missing":
        msg = "required field is missing"
    elif "input" in err and err["type"] != "value_error" and not isinstance(err["input"], dict):
        msg = f"{msg}, got {err['input']!r}"
    more = f" (and {len(errs) - 1} more problem(s))" if len(errs) > 1 else ""
    return InputError(path, f"{msg}{more} [{source}]")


@dataclass(frozen=True)
class Vehicle:
    """A validated vehicle (frozen). ``model`` is the pydantic tree, ``source`` where it came
    from; :meth:`to_mapping` returns a deep copy of the raw mapping it was built from."""

    model: VehicleModel
    source: str = "<mapping>"
    _mapping: dict = field(default_factory=dict, repr=False, compare=False)

    @classmethod
    def from_mapping(cls, mapping: dict, source: str = "<mapping>") -> "Vehicle":
        """Validate a raw vehicle mapping (as read from YAML). Raises InputError naming the path."""
        if not isinstance(mapping, dict):
            raise InputError(source, f"a vehicle file must be a mapping, got {type(mapping).__name__}")
        try:
            model = VehicleModel.model_validate(mapping)
        except ValidationError as exc:
            raise _first_error(exc, source) from None
        return cls(model=model, source=source, _mapping=copy.deepcopy(mapping))

    def to_mapping(self) -> dict:
        """Deep copy of the raw mapping (perturb it and call :meth:`from_mapping`)."""
        return copy.deepcopy(self._mapping)

    @property
    def name(self) -> str:
        return self.model.name

    @property
    def tank_names(self) -> tuple[str, ...]:
        """The tanks, in order (a staged vehicle: every stage's, first stage first)."""
        if self.model.stages is not None:
            return tuple(n for st in self.model.stages for n in st.tanks)
        return tuple(self.model.tanks)


def load_vehicle(path: str | Path) -> Vehicle:
    """Read and validate a vehicle YAML file (FileNotFoundError if absent, InputError if bad)."""
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(2, "no such file", str(p))
    text = read_text_file(p, str(p), "vehicle file")  # a directory, binary or unreadable file
    try:
        mapping: Any = parse_yaml(text, _SAFE_LOADER)
    except yaml.YAMLError as exc:
        raise InputError(str(p), f"not valid YAML: {str(exc).splitlines()[0]}") from None
    return Vehicle.from_mapping(mapping, source=str(p))
