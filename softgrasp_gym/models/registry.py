"""Builders from a registry: a registered name (default spec) or a spec instance."""

from __future__ import annotations


def build_registered(value, registry: dict[str, type], kind: str):
    """The builder of ``registry`` for ``value``: a name (its default spec) or an instance
    of one builder's ``spec_type``; a ValueError naming the value and the choices otherwise."""
    if isinstance(value, str):
        if value not in registry:
            raise ValueError(f"unknown {kind} {value!r}; expected one of {sorted(registry)}")
        return registry[value]()
    for builder in registry.values():
        if isinstance(value, builder.spec_type):
            return builder(value)
    raise ValueError(
        f"{kind} must be one of {sorted(registry)} or a {kind} spec "
        f"({', '.join(b.spec_type.__name__ for b in registry.values())}), got {value!r}"
    )
