"""The rows of an evaluation: which policies run, each once per combination of the variants it takes (exploration
rate, reflexes, perception) or with the settings its spec pins (`random reflex=explore`), named and checked before any
run or write."""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from pathlib import Path

from cleannav.evaluation.policies import (
    BUILTIN,
    PERCEPTION_VARIANTS,
    SCRIPTED_EYES,
    VARIANT_KINDS,
    check_known,
    make_policy,
)
from cleannav.navigation.registry import REFLEXES


@dataclass(frozen=True)
class Variants:
    """How each trained robot runs, every combination side by side as its own row: exploration rates
    (`epsilons`; 0 greedy, the DQN convention 0.05), scripted reflexes (`reflexes`: none, turn, walk, shield or
    explore; `cleannav.navigation.registry.REFLEXES`) and what it sees (`perceptions`: own or ground_truth;
    `PERCEPTION_VARIANTS`)."""

    epsilons: tuple[float, ...] = (0.0,)
    reflexes: tuple[str, ...] = ("none",)
    perceptions: tuple[str, ...] = ("own",)

    @classmethod
    def from_config(cls, cfg) -> Variants:
        """The variants of an evaluate config (`epsilons`, `reflexes`, `perceptions`: own where it names none)."""
        return cls(tuple(cfg.epsilons), tuple(cfg.reflexes), tuple(cfg.get("perceptions", ["own"])))

    def __post_init__(self) -> None:
        for field, noun, known in (
            ("reflexes", "reflex", REFLEXES),
            ("perceptions", "perception", PERCEPTION_VARIANTS),
        ):
            check_known(field, noun, getattr(self, field), known)


def row_names(specs: list[str]) -> list[str]:
    """A unique table row per policy: its name, a checkpoint's stem (its folder's name for `checkpoint.pt`),
    and a `-2`, `-3` ... suffix where two would still share one."""
    names: list[str] = []
    for spec in specs:
        path = Path(spec)
        base = (path.parent.name if path.stem == "checkpoint" else path.stem) if spec.endswith(".pt") else spec
        name, k = base, 1
        while name in names:
            k += 1
            name = f"{base}-{k}"
        names.append(name)
    return names


SETTINGS = {"eps": "epsilons", "reflex": "reflexes", "perception": "perceptions"}
"""The settings a policy spec may pin after its name (`random reflex=explore`), and the variant each pins."""
DEFAULTS = {"epsilons": 0.0, "reflexes": "none", "perceptions": "own"}
"""Each variant's value in a row of a policy that does not take it."""


@dataclass(frozen=True)
class Row:
    """One row of an evaluation: policy spec `spec` (entry `index` of `policies`) run as `name` at exploration rate
    `epsilon`, with reflexes `reflex`, seeing through `perception`; `kinds` are the variants its policy takes."""

    name: str
    spec: str
    index: int
    kinds: tuple[str, ...]
    epsilon: float = 0.0
    reflex: str = "none"
    perception: str = "own"

    @property
    def records(self) -> bool:
        """Whether a recorder films its first run: a robot that sees (a trained one)."""
        return "epsilons" in self.kinds


def parse_spec(spec: str, index: int) -> tuple[str, dict[str, str]]:
    """A policy spec's name or path and the settings it pins (`eps=`, `reflex=`, `perception=`), errors naming
    `policies[index]`."""
    base, *pins = str(spec).split()
    settings = {}
    for pin in pins:
        key, sep, value = pin.partition("=")
        if not sep or key not in SETTINGS:
            known = ", ".join(f"{k}=" for k in SETTINGS)
            raise ValueError(f"policies[{index}]: {pin!r} is not a setting (after the policy: {known})")
        settings[key] = value
    return base, settings


def policy_rows(specs: list[str], variants: Variants = None, names: list[str] | None = None) -> list[Row]:
    """Every row of `specs` (names or paths, each with optional pinned settings: `random reflex=explore`): a policy
    runs once per combination of the `variants` it takes (`policies.VARIANT_KINDS`: a trained robot takes all,
    `dirt_seeker` reflexes and perceptions, `random` reflexes), a pinned setting in place of its variant's list.
    A row is named after its policy (`names`, default `row_names`), then each setting off its default
    (`x eps=0.05 reflex=walk perception=ground_truth`)."""
    variants = variants or Variants()
    parsed = [parse_spec(spec, i) for i, spec in enumerate(specs)]
    bases = list(dict.fromkeys(base for base, _ in parsed))
    base_names = dict(zip(bases, names or row_names(bases)))
    rows = []
    for index, (base, pins) in enumerate(parsed):
        kinds = variant_kinds(base)
        lists = {
            kind: _pinned(kind, pins[key], index) if key in pins else getattr(variants, kind)
            for key, kind in SETTINGS.items()
        }
        unused = [f"{key}=" for key, kind in SETTINGS.items() if key in pins and kind not in kinds]
        if unused:
            raise ValueError(f"policies[{index}]: {base} takes no {unused[0]} setting")
        for epsilon, reflex, perception in itertools.product(
            *(lists[kind] if kind in kinds else (DEFAULTS[kind],) for kind in SETTINGS.values())
        ):
            suffix = (
                (f" eps={float(epsilon):g}" if float(epsilon) else "")
                + (f" reflex={reflex}" if reflex != "none" else "")
                + (f" perception={perception}" if perception != "own" else "")
            )
            rows.append(Row(base_names[base] + suffix, base, index, kinds, float(epsilon), reflex, perception))
    seen = [row.name for row in rows]
    twice = next((name for name in seen if seen.count(name) > 1), None)
    if twice:
        raise ValueError(f"policies: row {twice!r} comes twice (each policy and setting once)")
    return rows


def checked_rows(
    specs: list[str], variants: Variants, eyes: str = SCRIPTED_EYES, names: list[str] | None = None
) -> tuple[list[Row], dict]:
    """`policy_rows`, with every policy loaded (scripted ones seeing with `eyes`) and every row checked against its
    policy (`check`: the views its reflexes read, the perception it can take): errors come before any run or write."""
    rows, policies = policy_rows(specs, variants, names), {}
    for row in rows:
        if row.spec not in policies:
            policies[row.spec] = make_policy(row.spec, row.index, eyes)
        policies[row.spec].check(row.index, row.reflex, row.perception)
    return rows, policies


def variant_kinds(base: str) -> tuple[str, ...]:
    """The variants a policy takes, from its class (`policies.ScriptedPolicy.variants`), without loading it."""
    return BUILTIN[base].variants if base in BUILTIN else VARIANT_KINDS


def _pinned(kind: str, value: str, index: int) -> tuple:
    """A pinned setting's value as its variant's one-entry list, checked as `Variants` checks the lists."""
    if kind == "epsilons":
        try:
            rate = float(value)
        except ValueError:
            rate = -1.0
        if not 0.0 <= rate <= 1.0:
            raise ValueError(f"policies[{index}]: eps={value} is not a rate in [0, 1]")
        return (rate,)
    noun, known = ("reflex", REFLEXES) if kind == "reflexes" else ("perception", PERCEPTION_VARIANTS)
    check_known(f"policies[{index}]", noun, (value,), tuple(known))
    return (value,)
