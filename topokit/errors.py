"""The toolkit's own exception types.

Every error a user can cause by bad input is one of these, with a message that says what was
wrong and how to fix it. They subclass the matching builtin (``ValueError``, ``LookupError``) so
generic ``except ValueError`` code keeps working.
"""

from __future__ import annotations

import difflib
import os
from collections.abc import Iterable


def named(what: str, name: str) -> str:
    """``what`` with its name quoted, for messages (``"the graph 'NET-46'"``); just ``what`` when unnamed."""
    return f"{what} {name!r}" if name else what


class TopokitError(Exception):
    """Base class of every error raised on purpose by topokit, atlas and snn."""


class InvalidGraphError(TopokitError, ValueError):
    """A matrix, edge list or graph object that cannot be a weighted directed graph."""


class EmptyGraphError(InvalidGraphError):
    """A graph with no nodes, or with no edges where an algorithm needs some."""


class LabelMismatchError(InvalidGraphError):
    """Node labels (names, roles) whose count does not match the number of nodes."""


class GraphFormatError(TopokitError, ValueError):
    """A file that is neither a matrix with a header, an edge list nor GraphML."""


class DamagedFileError(TopokitError, ValueError):
    """A file written by the toolkit that cannot be read back or fails its checksum."""


class ConstraintError(TopokitError, ValueError):
    """Parameters or rules that cannot be satisfied (e.g. no cluster passes a filter)."""


def closest_names(name: str, known: list[str], n: int = 5) -> list[str]:
    """Up to ``n`` known names closest to ``name``: case-insensitive equals first ('MOP' -> 'MOp'),
    then difflib's closest ignoring case (ties: longer common prefix), then names containing it."""
    by_lower: dict[str, list[str]] = {}
    for k in known:
        by_lower.setdefault(k.lower(), []).append(k)
    lowered = name.lower()
    ranked = list(by_lower.get(lowered, []))
    scored = []
    for k in by_lower:
        ratio = difflib.SequenceMatcher(None, lowered, k).ratio()
        if ratio >= 0.5:
            scored.append((-ratio, -len(os.path.commonprefix([lowered, k])), k))
    for *_, match in sorted(scored)[:n]:
        ranked += by_lower[match]
    if not ranked:
        ranked = [k for k in known if lowered in k.lower()]
    return list(dict.fromkeys(ranked))[:n]


def _plural(noun: str) -> str:
    """English plural of a noun phrase's last word: family -> families, class -> classes, mode -> modes;
    a word that is already plural stays (settings, ties, rules)."""
    if noun.endswith("s") and not noun.endswith(("ss", "us", "is", "as")):
        return noun
    if noun.endswith("y") and noun[-2:-1] not in "aeiou":
        return noun[:-1] + "ies"
    return noun + ("es" if noun.endswith(("s", "x", "ch", "sh")) else "s")


class UnknownNameError(TopokitError, LookupError):
    """A node, region, task or option name that does not exist; suggests the closest names.

    Parameters
    ----------
    kind : str
        What was looked up (``"node"``, ``"region"``, ``"null model"``, ...), for the message.
    name : str
        The name given.
    known : iterable of str
        Every valid name; up to five closest ones become :attr:`suggestions`.

    Examples
    --------
    >>> from topokit import UnknownNameError
    >>> str(UnknownNameError("region", "MOP", ["MOp", "MOs", "SSp"]))
    "unknown region 'MOP'; did you mean 'MOp', 'MOs'? (3 regions are known)"
    """

    def __init__(self, kind: str, name: str, known: Iterable[str]):
        known = list(known)
        close = closest_names(str(name), known)
        hint = f"; did you mean {', '.join(map(repr, close))}?" if close else ""
        super().__init__(f"unknown {kind} {name!r}{hint} ({len(known)} {_plural(kind)} are known)")
        self.kind, self.name, self.suggestions = kind, name, close

    def __str__(self) -> str:  # LookupError would otherwise repr() the message
        return self.args[0]
