"""A stage's share of the spec: the values its `reads` names, and nothing else (issue 23).

A stage's cache key hashes the spec values at its `reads` paths. A stage whose `run` read a value it does not
list would be reused from the cache after that value changed: a silent wrong answer. So `run` receives a
`SpecShare`, which hands out the listed values (a whole section, or single fields of one) and refuses every
other with `UndeclaredRead`, an internal error the runner reports as a bug in pnsa. `reads` is then correct by
construction: a stage that reads more than it lists fails the first time that read runs.
"""

from __future__ import annotations

from typing import Any


class UndeclaredRead(RuntimeError):
    """A stage read a spec value its `reads` does not name (a bug in pnsa, not in the spec)."""


def _tree(paths: tuple[str, ...]) -> dict[str, Any]:
    """{"codesign": True, "limits": {"slider_force": True}} of ("codesign", "limits.slider_force"): True is a
    whole subtree."""
    tree: dict[str, Any] = {}
    for path in paths:
        node = tree
        *parents, leaf = path.split(".")
        for part in parents:
            child = node.get(part)
            if child is True:
                break
            node = node.setdefault(part, {})
        else:
            node[leaf] = True
    return tree


class SpecShare:
    """Attribute access to a spec (or one of its sections) restricted to a tree of allowed names."""

    __slots__ = ("_obj", "_allowed", "_path", "_owner")

    def __init__(self, obj: Any, allowed: dict[str, Any], path: str, owner: str) -> None:
        object.__setattr__(self, "_obj", obj)
        object.__setattr__(self, "_allowed", allowed)
        object.__setattr__(self, "_path", path)
        object.__setattr__(self, "_owner", owner)

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__"):
            raise AttributeError(name)
        where = f"{self._path}.{name}" if self._path else name
        sub = self._allowed.get(name)
        if sub is None:
            raise UndeclaredRead(f"the {self._owner} stage read spec value {where!r}, which its `reads` does not name "
                                 "(its cache key would miss a change of it)")  # fmt: skip
        value = getattr(self._obj, name)
        if sub is True or value is None:
            return value
        return SpecShare(value, sub, where, self._owner)

    def __setattr__(self, name: str, value: Any) -> None:
        raise TypeError("a stage's spec share is read-only")

    def __repr__(self) -> str:
        return f"SpecShare({self._owner}: {self._path or 'spec'} {sorted(self._allowed)})"


def share(spec: Any, reads: tuple[str, ...], owner: str) -> SpecShare:
    """The part of `spec` at the dotted paths `reads`, for the stage `owner`'s run."""
    return SpecShare(spec, _tree(reads), "", owner)
