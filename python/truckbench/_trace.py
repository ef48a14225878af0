"""The trace as columns: nested sample fields flattened into dotted column names."""

from __future__ import annotations

# Lists whose length varies from sample to sample: no fixed columns.
_VARIABLE = {"controller.plan", "controller.rejected"}
_AXES = "xyzw"


def _flatten(prefix: str, v, out: dict) -> None:
    if isinstance(v, dict):
        for k, x in v.items():
            _flatten(f"{prefix}.{k}" if prefix else k, x, out)
    elif isinstance(v, list):
        if prefix in _VARIABLE:
            return
        # Points and quaternions: .x .y .z (.w); anything else: its index.
        named = len(v) <= 4 and all(isinstance(x, (int, float)) for x in v)
        for i, x in enumerate(v):
            _flatten(f"{prefix}.{_AXES[i] if named else i}", x, out)
    else:
        out[prefix] = v


def _array(values: list):
    try:
        import numpy
    except ImportError:
        return values
    present = [v for v in values if v is not None]
    if all(isinstance(v, bool) for v in present) and len(present) == len(values):
        return numpy.array(values, dtype=bool)
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in present):
        return numpy.array([float("nan") if v is None else v for v in values], dtype=float)
    return numpy.array(values, dtype=object)


def columns(samples: list[dict]) -> dict:
    """One column per flattened field, in the order fields first appear; a field a sample
    lacks is None (NaN in a numeric numpy column)."""
    rows = []
    names: dict[str, None] = {}
    for s in samples:
        flat: dict = {}
        _flatten("", s, flat)
        rows.append(flat)
        names.update(dict.fromkeys(flat))
    return {n: _array([r.get(n) for r in rows]) for n in names}
