"""The offset methods, one entry each. The command line's --method and --methods choices, the
offset operator's enum (and the panel's and the preferences'), the batch's default set and the
design document read this table: adding a method is one entry here, no import by name.
Paper: each entry's own (`Method.paper`); the notes of each folder are docs/methods/*.md.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from typing import Callable

from ..errors import InputError
from .bastl import exact_offset
from .elber import elber as elber_cohen  # `elber` names the sub-package
from .satoh import baselines, pair


@dataclass(frozen=True)
class Method:
    """An offset method: `offset_entities(entities, distance, tolerance, **options)` returns
    the result entities (with meta) or raises InputError; core.offset.offset validates the
    common arguments first."""
    name: str                  # --method value; the operator's enum id is NAME (upper case)
    label: str                 # the panel's name
    description: str           # one line: what it makes (the panel's tooltip)
    paper: str                 # what it implements: a paper, or the baseline it shows
    offset_entities: Callable
    batch_default: bool = False  # run by diagnose and render without --methods
    keeps_domain: bool = False   # results are S + d N at the base's own (u, v), on its domain
    # (elber over the base's knot spans, the baselines on their source's domain): its trims
    # carry over (core.offset.carry_trims); pair fits in the pair's frames, exact makes pieces

    @property
    def enum_id(self) -> str:
        return self.name.upper()

    @property
    def options(self) -> tuple[str, ...]:
        """The options (keyword names) its offset_entities takes beyond the arguments every
        method has (entities, distance, tolerance, progress), read from its signature (a
        baseline's bound `baseline` is none): what core.offset.offset may pass it."""
        import inspect
        bound = getattr(self.offset_entities, "keywords", {})
        return tuple(name for name, parameter
                     in inspect.signature(self.offset_entities).parameters.items()
                     if name not in COMMON_ARGUMENTS and name not in bound
                     and parameter.kind in (parameter.POSITIONAL_OR_KEYWORD,
                                            parameter.KEYWORD_ONLY))


COMMON_ARGUMENTS = ("entities", "distance", "tolerance", "progress")


def _baseline(name):
    return partial(baselines.offset_entities, baseline=name)


METHODS = (
    Method("elber", "Elber-Cohen", "Spline approximation with a certified global error bound",
           "Elber, Cohen: Error bounded variable distance offset operator for free form "
           "curves and surfaces (1991)", elber_cohen.offset_entities, batch_default=True,
           keeps_domain=True),
    Method("pair", "G1 Pair", "Two G1-joined surfaces offset with no gap and no crease "
           "(Satoh et al.)", "Satoh, Matsuyama, Konno, Tokuyama: High-quality approximation "
           "technique for two G1-continuous offset surfaces", pair.offset_entities,
           batch_default=True),
    Method("exact", "Exact Rational", "Exact rational offset of quadratic triangular patches "
           "(Bastl et al.)", "Bastl, Juettler, Kosinka, Lavicka: Computing exact rational "
           "offsets of quadratic triangular Bezier surface patches",
           exact_offset.offset_entities),
    Method("farouki", "Farouki", "Baseline: Farouki's offset approximation",
           "baseline of the pair method (Satoh et al.'s comparison)", _baseline("farouki"),
           keeps_domain=True),
    Method("hoschek", "Hoschek", "Baseline: Hoschek's least-squares offset approximation",
           "baseline of the pair method (Satoh et al.'s comparison)", _baseline("hoschek"),
           keeps_domain=True),
    Method("independent", "Independent", "Baseline: each surface offset on its own, gaps and "
           "creases allowed", "baseline of the pair method: no common boundary kept",
           _baseline("independent"), batch_default=True, keeps_domain=True),
)

NAMES = tuple(method.name for method in METHODS)
BATCH_DEFAULT = tuple(method.name for method in METHODS if method.batch_default)
KEEPS_DOMAIN = tuple(method.name for method in METHODS if method.keeps_domain)
ENUM_ITEMS = tuple((method.enum_id, method.label, method.description) for method in METHODS)
_BY_NAME = {method.name: method for method in METHODS}


def method(name: str) -> Method:
    """The Method called `name`, or InputError naming the choices."""
    try:
        return _BY_NAME[name]
    except (KeyError, TypeError):
        raise InputError(f"unknown offset method {name!r} (choose from "
                         f"{', '.join(NAMES)})") from None
