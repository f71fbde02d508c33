"""Campaign files (``configs/campaigns/*.yaml``): a base scenario, swept, seeded, with and without mismatch.

Example (schema :class:`Campaign`; unknown keys are refused with the legal ones listed)::

    name: head_on
    study: V-A1                        # which thesis study (mavp.eval.thesis): tables, figures, targets
    scenario: head_on                  # configs/scenarios/<name>.yaml, or a path (relative: to this file)
    seeds: 16                          # seeds 0..15, or an explicit list [0, 3, 7]
    overrides: {duration_s: 15}        # dotted scenario fields changed for every run
    axes:                              # the cartesian product of the axes is the set of cases
      - {name: N, path: planner.horizon, values: [10, 14, 18, 22, 26]}
      - {name: steering, path: planner.steering.enabled, values: [false, true]}
      - name: dt_s                     # several fields per value: one ``sets`` mapping per value
        values: [0.05, 0.10]
        sets: [{rate_hz: 20}, {rate_hz: 10}]
    variants: [nominal, mismatch]      # mavp.eval.realism: the planner's own model, and the mismatched plant
    combine: product                   # or one_at_a_time: each axis alone, the others at their first value

An axis with ``path: scenario`` swaps the base scenario (its values are scenario names or paths).

Dotted paths address the scenario's fields; inside ``planner.*`` a nested section (``planner.steering``,
``planner.weights``) is filled from ``configs/planner/default.yaml`` first, so setting one key keeps the
others. Variants are applied before the axes (an axis that sets ``fidelity.actuation_lag_s`` sets the total
lag). One run = (case, variant, seed); its directory is ``OUT/runs/<case>/<variant>/seed<NN>/``.
"""

from __future__ import annotations

import copy
import itertools
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from pydantic import Field, model_validator

from mavp.eval.realism import VARIANTS, apply_variant
from mavp.schema import CONFIG_DIR, StrictModel, load_yaml
from mavp.sim.scenario import SCENARIO_DIR, Scenario, load_scenario

CAMPAIGN_DIR = CONFIG_DIR / "campaigns"
Study = Literal["V-A1", "V-A2", "V-B", "V-C", "VI-A", "VI-B.1", "VI-B.2", "smoke"]


class Axis(StrictModel):
    """One swept dimension: ``values`` label the cases; either ``path`` gets the value, or ``sets[i]``
    (a mapping of dotted paths to values) is applied for ``values[i]``."""

    name: str = Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*$", description="column name in tables")
    values: tuple[Any, ...] = Field(min_length=1)
    path: str | None = None
    sets: tuple[dict[str, Any], ...] | None = None

    @model_validator(mode="after")
    def _one_way(self) -> Axis:
        if (self.path is None) == (self.sets is None):
            raise ValueError(f"axis {self.name!r} needs exactly one of 'path' or 'sets'")
        if self.sets is not None and len(self.sets) != len(self.values):
            raise ValueError(f"axis {self.name!r}: {len(self.values)} values but {len(self.sets)} sets")
        return self

    def changes(self, i: int) -> dict[str, Any]:
        if self.path is not None:
            return {self.path: self.values[i]}
        assert self.sets is not None
        return dict(self.sets[i])


class Campaign(StrictModel):
    name: str = Field(pattern=r"^[A-Za-z0-9_.-]+$")
    description: str = ""
    study: Study
    scenario: str = Field(description="base scenario: name in configs/scenarios or a path")
    seeds: int | tuple[int, ...] = Field(default=4, description="count (0..n-1) or explicit list")
    overrides: dict[str, Any] = Field(default_factory=dict, description="dotted scenario fields, every run")
    axes: tuple[Axis, ...] = ()
    variants: tuple[str, ...] = ("nominal", "mismatch")
    combine: Literal["product", "one_at_a_time"] = "product"

    @model_validator(mode="after")
    def _check(self) -> Campaign:
        unknown = [v for v in self.variants if v not in VARIANTS]
        if unknown:
            raise ValueError(f"unknown variant(s) {unknown}; known: {sorted(VARIANTS)}")
        names = [a.name for a in self.axes]
        if len(set(names)) != len(names):
            raise ValueError(f"axis names must be unique: {names}")
        if isinstance(self.seeds, int) and self.seeds < 1:
            raise ValueError("seeds must be >= 1")
        return self

    @property
    def seed_list(self) -> tuple[int, ...]:
        return tuple(range(self.seeds)) if isinstance(self.seeds, int) else tuple(self.seeds)


@dataclass(frozen=True)
class RunSpec:
    """One run of a campaign: the scenario to fly (all changes applied), its seed and where it goes."""

    case: str                       # e.g. "N=18,steering=False"
    case_values: dict[str, Any]     # axis name -> value
    variant: str
    seed: int
    scenario: Scenario
    rel_dir: str                    # relative to the campaign's output directory

    @property
    def key(self) -> str:
        return self.rel_dir


def load_campaign(name_or_path: str | Path) -> tuple[Campaign, Path]:
    """A campaign by path or by name from ``configs/campaigns/``; returns it and its file."""
    path = Path(name_or_path)
    if not path.suffix and not path.exists():
        path = CAMPAIGN_DIR / f"{name_or_path}.yaml"
    return load_yaml(Campaign, path), path


def _base_scenario(c: Campaign, campaign_file: Path | None) -> Scenario:
    p = Path(c.scenario)
    if p.suffix:
        if not p.is_absolute() and campaign_file is not None and (campaign_file.parent / p).exists():
            p = campaign_file.parent / p
        elif not p.exists() and (SCENARIO_DIR / p.name).exists():
            p = SCENARIO_DIR / p.name
        return load_scenario(p)
    return load_scenario(c.scenario)


def set_path(data: dict[str, Any], path: str, value: Any) -> None:
    """``data[a][b][c] = value`` for ``path = "a.b.c"``; planner sections are filled from the default file. A
    number indexes a list that exists (``obstacles.0.keep_away_m``: the first obstacle's field)."""
    keys = path.split(".")
    cur: Any = data
    for depth, k in enumerate(keys[:-1]):
        if isinstance(cur, list):
            cur = cur[_index(cur, k, path)]
            continue
        nxt = cur.get(k)
        if not isinstance(nxt, dict | list):
            nxt = {}
            if depth == 1 and keys[0] == "planner":  # keep the section's other defaults
                from onboard.planner.config import load_planner_config

                section = load_planner_config().model_dump(mode="json").get(k)
                nxt = copy.deepcopy(section) if isinstance(section, dict) else {}
            cur[k] = nxt
        cur = nxt
    if isinstance(cur, list):
        cur[_index(cur, keys[-1], path)] = value
    else:
        cur[keys[-1]] = value


def _index(items: list[Any], key: str, path: str) -> int:
    if not key.isdigit() or int(key) >= len(items):
        raise ValueError(f"{path}: {key!r} is not an index of a list of {len(items)}")
    return int(key)


def apply_changes(sc: Scenario, changes: dict[str, Any]) -> Scenario:
    data = sc.model_dump(mode="json", exclude_none=True)
    for path, value in changes.items():
        set_path(data, path, value)
    return Scenario.model_validate(data)


def _label(v: Any) -> str:
    s = f"{v:g}" if isinstance(v, float) else str(v)
    return re.sub(r"[^A-Za-z0-9_.+-]", "_", s)


def case_indices(c: Campaign) -> list[tuple[int, ...]]:
    """The cases as index tuples into the axes' values (``combine``)."""
    if c.combine == "product":
        return list(itertools.product(*[range(len(a.values)) for a in c.axes]))
    cases = [tuple(0 for _ in c.axes)]
    for k, a in enumerate(c.axes):
        for i in range(1, len(a.values)):
            cases.append(tuple(i if j == k else 0 for j in range(len(c.axes))))
    return cases


def expand(c: Campaign, campaign_file: Path | None = None) -> list[RunSpec]:
    """Every run of the campaign, in a stable order (case, variant, seed)."""
    runs: list[RunSpec] = []
    for idx in case_indices(c):
        values = {a.name: a.values[i] for a, i in zip(c.axes, idx, strict=True)}
        case = ",".join(f"{k}={_label(v)}" for k, v in values.items()) or "base"
        base_name = c.scenario
        changes: dict[str, Any] = {}
        for a, i in zip(c.axes, idx, strict=True):
            if a.path == "scenario":
                base_name = str(a.values[i])
            else:
                changes.update(a.changes(i))
        base = _base_scenario(c.model_copy(update={"scenario": base_name}), campaign_file)
        if c.overrides:
            base = apply_changes(base, c.overrides)
        for variant in c.variants:
            for seed in c.seed_list:
                sc = apply_variant(base, variant, seed)
                if changes:
                    sc = apply_changes(sc, changes)
                runs.append(RunSpec(case, values, variant, seed, sc, f"runs/{case}/{variant}/seed{seed:02d}"))
    return runs
