"""[body_regions] overrides and [labels]: label id -> body region (CONTRACT §2)."""

from __future__ import annotations

import re
from collections.abc import Mapping

from ..criterion.regions import ISO_TS_15066_TABLE, BodyRegion
from ..errors import ConfigError
from .reader import Reader
from .types import STRICTEST

#: A label key as CONTRACT §2 writes it: "0" or an ASCII decimal without sign, leading zero or "_".
_CANONICAL_ID = re.compile(r"(0|[1-9][0-9]*)")


def parse_regions(r: Reader) -> dict[str, BodyRegion]:
    regions = dict(ISO_TS_15066_TABLE)
    for name in r.table:
        sub = r.sub(name)
        sub.check_keys({"max_force", "spring_constant", "effective_mass"})
        base = regions.get(name)
        if base is None:
            missing = [k for k in ("max_force", "spring_constant", "effective_mass") if k not in sub.table]
            if missing:
                raise sub.fail(
                    missing[0],
                    f"unknown body region {name!r}: a new region needs "
                    "max_force, spring_constant and effective_mass",
                )
            base = BodyRegion(name, 0.0, 1.0, 1.0)
        values = {}
        for key in ("max_force", "spring_constant", "effective_mass"):
            v = sub.number(key, getattr(base, key))
            assert v is not None
            if key == "max_force" and v < 0 or key != "max_force" and v <= 0:
                raise sub.fail(key, f"invalid value {v}")
            values[key] = v
        regions[name] = BodyRegion(name, transient_allowed=base.transient_allowed, **values)
    return regions


def parse_labels(r: Reader, regions: Mapping[str, BodyRegion]) -> tuple[dict[int, str], frozenset[int]]:
    labels: dict[int, str] = {}
    ignore: set[int] = set()
    for key, value in r.table.items():
        if key == "ignore":
            if not isinstance(value, list) or not all(
                isinstance(v, int) and not isinstance(v, bool) for v in value
            ):
                raise r.fail(key, "expected a list of integer label ids")
            ignore.update(value)
            continue
        label = _label_id(r, key)
        if not isinstance(value, str) or (value not in regions and value != STRICTEST):
            raise r.fail(key, f"unknown body region {value!r} (known: {', '.join(regions)}, {STRICTEST})")
        labels[label] = value
    if not labels:
        raise ConfigError("at least one label id must map to a body region", file=r.file, where="[labels]")
    both = ignore & set(labels)
    if both:
        raise r.fail("ignore", f"label ids both mapped and ignored: {sorted(both)}")
    return labels, frozenset(ignore)


def _label_id(r: Reader, key: str) -> int:
    """The label id of a [labels] key; ConfigError unless it is a plain decimal integer.

    int() accepts "03", "+3", "3_0" and non-ASCII digits ("٣"); each would alias another id
    (the later entry silently winning), so only the canonical spelling is accepted.
    """
    if not _CANONICAL_ID.fullmatch(key):
        raise r.fail(
            key,
            f"label key {key!r} is not a plain decimal integer (write ids as 0, 3, 12: "
            "no sign, leading zero, underscore or non-ASCII digit)",
        )
    return int(key)
