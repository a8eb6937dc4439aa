"""The `--faults` mix of a sweep: which fraction of each fleet goes wrong, and how (pure).

    mobility:0.1,power_off:0.05,stuck:0.05

Each kind takes a fraction of the rovers other than the leader (rounded, at least one when
the fraction is above zero), drawn without replacement from the run's own seeded generator:

- `mobility`: wanders at random once the station first drives it, still talks (Sec. 5.4.2);
- `stuck`: ignores every command once driven, still talks (a mobility fault that stands);
- `power_off`: powered off (silent everywhere) 5-60 s after it is first driven (Sec. 5.4.3).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from sitl.scenario import FaultSpec, Scenario

KINDS = ("mobility", "stuck", "power_off")


class FaultMixError(ValueError):
    """A `--faults` value that cannot be read; the message says which part."""


@dataclass(frozen=True, slots=True)
class FaultMix:
    fractions: tuple[tuple[str, float], ...] = ()

    def __str__(self) -> str:
        return ",".join(f"{k}:{f:g}" for k, f in self.fractions) or "none"


def parse_faults(text: str) -> FaultMix:
    if not text.strip() or text.strip() == "none":
        return FaultMix()
    out: dict[str, float] = {}
    for part in text.split(","):
        kind, sep, value = part.strip().partition(":")
        if not sep or kind not in KINDS:
            raise FaultMixError(
                f"--faults: {part.strip()!r} is not KIND:FRACTION with KIND one "
                f"of {', '.join(KINDS)}"
            )
        try:
            fraction = float(value)
        except ValueError:
            raise FaultMixError(f"--faults: {value!r} is not a number") from None
        if not 0.0 <= fraction <= 1.0:
            raise FaultMixError(f"--faults: {kind} fraction must be 0-1, got {fraction:g}")
        out[kind] = fraction
    if sum(out.values()) > 1.0:
        raise FaultMixError("--faults: the fractions add up to more than 1")
    return FaultMix(tuple(out.items()))


def with_faults(scenario: Scenario, mix: FaultMix, rng: np.random.Generator) -> Scenario:
    """The scenario with the mix's faults on rovers drawn from `rng` (never the leader)."""
    pool = [r.system_id for r in scenario.rovers if r.system_id != scenario.leader]
    order = [int(x) for x in rng.permutation(pool)]
    faults: list[FaultSpec] = []
    for kind, fraction in mix.fractions:
        count = max(1, round(fraction * len(pool))) if fraction > 0 else 0
        chosen, order = order[:count], order[count:]
        for rover in chosen:
            if kind == "mobility":
                faults.append(FaultSpec("mobility", rover=rover, on_driven=True))
            elif kind == "stuck":
                faults.append(FaultSpec("mobility", rover=rover, on_driven=True, ignore=True))
            else:
                delay = float(rng.uniform(5.0, 60.0))
                faults.append(FaultSpec("power_off", rover=rover, after_driven_s=delay))
    return replace(scenario, faults=(*scenario.faults, *faults))
