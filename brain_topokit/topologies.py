"""What a GRAPH argument names, for ``topokit score`` and ``topokit search``: a preset (``net31``,
``net46``, ``net49``, ``net46-authors``, ``netrand`` = NET-Rand of NET-46), an ARS baseline
(``linear``, ``mlp``, ``lstm``), an SB3 baseline (``ppo``, ``recurrent-ppo``), a LayeredGraph file
(``.json`` / ``.graphml``, :meth:`topokit.LayeredGraph.save`) or, for search, a ``topokit select``
candidates folder (every candidate of its ``summary.csv``, in rank order)."""

from __future__ import annotations

from pathlib import Path

PRESET_NAMES = ("net31", "net46", "net49", "net46-authors", "netrand")


def resolve(spec: str, netrand_seed: int = 0):
    """A LayeredGraph or a baseline name for one GRAPH argument."""
    from topokit.errors import GraphFormatError, UnknownNameError
    from topokit.layered import LayeredGraph
    from topokit.netrand import net_rand

    from atlas import presets
    from snn.policies import BASELINES
    from snn.sb3 import SB3_BASELINES

    key = spec.lower()
    if key in BASELINES + SB3_BASELINES:
        return key
    if key in ("net31", "net46", "net49"):
        return getattr(presets, key)()
    if key == "net46-authors":
        return presets.net46(edges="authors")
    if key == "netrand":
        return net_rand(presets.net46(), seed=netrand_seed, name="NET-Rand")
    path = Path(spec)
    if path.suffix.lower() in (".json", ".graphml") or path.is_file():
        return LayeredGraph.load(path)
    if "/" in spec or "\\" in spec:  # meant as a path, not as a name
        raise GraphFormatError(f"no such file: {spec}; give a LayeredGraph file (.json or .graphml; for search also a topokit "
                               f"select folder) or a preset ({', '.join(PRESET_NAMES)})")
    raise UnknownNameError("graph", spec, PRESET_NAMES + BASELINES + SB3_BASELINES)


def candidates_folder(folder: Path) -> dict:
    """``{name: LayeredGraph}`` of a ``topokit select`` output folder, in the rank order of its summary."""
    import pandas as pd

    from topokit.errors import GraphFormatError
    from topokit.layered import LayeredGraph

    summary = folder / "summary.csv"
    if not summary.is_file():
        raise GraphFormatError(f"{folder} is not a candidates folder: it has no summary.csv (write one with "
                               "`topokit select --out FOLDER`)")
    try:
        table = pd.read_csv(summary)
    except (ValueError, pd.errors.ParserError) as exc:  # EmptyDataError is a ValueError
        raise GraphFormatError(f"{summary} cannot be read as a table ({exc})") from None
    if "name" not in table.columns:
        raise GraphFormatError(f"{summary} has no 'name' column (columns: {', '.join(map(str, table.columns))}); "
                               "write the folder with `topokit select --out FOLDER`")
    names = table["name"].astype(str).tolist()
    missing = [n for n in names if not (folder / f"{n}.json").is_file()]
    if missing:
        raise GraphFormatError(f"{summary} lists {missing[0]!r}, but {folder / (missing[0] + '.json')} is not there")
    return {name: LayeredGraph.load(folder / f"{name}.json") for name in names}


def resolve_many(specs, netrand_seed: int = 0) -> dict:
    """``{name: entry}`` of GRAPH arguments (folders expand to their candidates); a name given twice is an error."""
    from topokit.errors import ConstraintError

    out: dict = {}
    for spec in specs:
        path = Path(spec)
        found = candidates_folder(path) if path.is_dir() else {None: resolve(spec, netrand_seed)}
        for name, entry in found.items():
            name = name or (entry if isinstance(entry, str) else (entry.name or spec))
            if name in out:
                raise ConstraintError(f"two candidates are named {name!r}; give each GRAPH once (rename a "
                                      "LayeredGraph file's 'name' to keep both)")
            out[name] = entry
    return out
