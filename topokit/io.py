"""Reading and writing graph files: CSV matrix with a header, CSV edge list, GraphML.

A *matrix CSV* has the node names as its first row and first column (the Oh 2014 layout: rows are
sources; an empty or 0 cell is no edge). An *edge-list CSV* has a header with ``source,target`` and
optionally ``weight`` (and ``role`` columns are not read from it); every line is an edge, so a weight
of 0 is refused rather than dropped. Files are UTF-8. :func:`read_graph` tells the two apart by
their header. Every file is written atomically (:mod:`topokit.files`).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from topokit.convert import from_networkx, to_networkx
from topokit.errors import GraphFormatError, InvalidGraphError
from topokit.files import atomic_path
from topokit.graph import Graph

EDGE_LIST_HEADER = ("source", "target", "weight")


def _rows(path: Path) -> list[list[str]]:
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise GraphFormatError(f"{path} is not UTF-8 text (byte {exc.object[exc.start]:#04x} at offset {exc.start}); "
                               "save it as UTF-8 (e.g. iconv -f latin1 -t utf-8), or it is not a CSV at all") from None
    delimiter = "\t" if path.suffix.lower() in (".tsv", ".tab") else ","
    rows = [r for r in csv.reader(text.splitlines(), delimiter=delimiter) if any(c.strip() for c in r)]
    if not rows:
        raise GraphFormatError(f"{path} is empty")
    return rows


def _read_matrix(rows: list[list[str]], path: Path, name: str) -> Graph:
    header = [c.strip() for c in rows[0][1:]]
    body = rows[1:]
    if len(body) != len(header):
        raise GraphFormatError(f"{path}: a matrix CSV needs as many rows ({len(body)}) as named columns ({len(header)})")
    row_names = [r[0].strip() for r in body]
    if row_names != header:
        raise GraphFormatError(f"{path}: the first column must repeat the header's node names in the same order")
    for line_no, r in enumerate(body, start=2):
        if len(r) - 1 != len(header):
            raise GraphFormatError(f"{path}, line {line_no}: every row must have {len(header)} values, "
                                   f"this one has {len(r) - 1}")
    try:
        values = np.array([[float(c) if c.strip() else 0.0 for c in r[1:]] for r in body])
    except ValueError as exc:
        raise GraphFormatError(f"{path}: matrix cells must be numbers ({exc})") from None
    return Graph(values, nodes=tuple(header), name=name)


def _read_edge_list(rows: list[list[str]], path: Path, name: str, directed: bool) -> Graph:
    header = [c.strip().lower() for c in rows[0]]
    col = {k: header.index(k) for k in EDGE_LIST_HEADER if k in header}
    nodes: dict[str, int] = {}
    src, dst, w = [], [], []
    for line_no, r in enumerate(rows[1:], start=2):
        try:
            s, t = r[col["source"]].strip(), r[col["target"]].strip()
            weight = float(r[col["weight"]]) if "weight" in col else 1.0
        except (IndexError, ValueError) as exc:
            raise GraphFormatError(f"{path}, line {line_no}: cannot read an edge ({exc})") from None
        if weight == 0:
            raise InvalidGraphError(f"{path}, line {line_no}: the edge {s} -> {t} has weight 0, which is no edge; "
                                    "drop the line or give it a weight > 0")
        src.append(nodes.setdefault(s, len(nodes)))
        dst.append(nodes.setdefault(t, len(nodes)))
        w.append(weight)
    if not nodes:
        raise GraphFormatError(f"{path}: the edge list has a header but no edges")
    n = len(nodes)
    pairs = np.array(src) * n + np.array(dst)
    if len(np.unique(pairs)) != len(pairs):
        raise InvalidGraphError(f"{path}: the edge list repeats an edge; merge duplicates first")
    adj = sp.csr_array((w, (src, dst)), shape=(n, n))
    if not directed:
        adj = adj.maximum(adj.T)
    return Graph(adj, nodes=tuple(nodes), directed=directed, name=name)


def read_graph(path, *, directed: bool = True) -> Graph:
    r"""Read a matrix CSV, an edge-list CSV (``source,target[,weight]``) or a GraphML file.

    The format is told by the suffix (``.graphml``) or, for CSV, by the header: ``source`` and
    ``target`` columns make an edge list, node names as first row and first column a matrix (see
    the module docstring). ``.tsv`` and ``.tab`` files are read tab-separated. GraphML is read by
    :func:`networkx.read_graphml`; its ``weight`` edge attribute and ``role`` node attribute are
    kept. The graph is named after the file's stem.

    Parameters
    ----------
    path : str or os.PathLike
        The file, UTF-8 text.
    directed : bool, default True
        For an edge list: False reads every line as an unordered pair (a symmetric graph whose
        reciprocal weights combine by max). Matrices and GraphML carry their own direction.

    Returns
    -------
    Graph
        The graph, nodes in the file's order.

    Raises
    ------
    GraphFormatError
        If there is no such file, it is a folder, not UTF-8, not a matrix, edge list or GraphML,
        or a row or cell cannot be read (the message names the line).
    InvalidGraphError
        If an edge list has a weight of 0 or repeats an edge, or a weight is negative or NaN.

    See Also
    --------
    write_matrix_csv, write_edge_list_csv, write_graphml : The writers.

    Examples
    --------
    >>> from pathlib import Path
    >>> import topokit
    >>> _ = Path("edges.csv").write_text("source,target,weight\nx,y,0.5\ny,z,2\n")
    >>> g = topokit.read_graph("edges.csv")
    >>> g, g.weight("y", "z")
    (Graph('edges', 3 nodes, 2 edges, directed), 2.0)
    >>> topokit.read_graph("edges.csv", directed=False)
    Graph('edges', 3 nodes, 2 edges, undirected)
    """
    path = Path(path)
    if path.is_dir():
        raise GraphFormatError(f"{path} is a folder; give a graph file in it (matrix CSV, edge-list CSV or GraphML)")
    if not path.is_file():
        raise GraphFormatError(f"no such file: {path}")
    name = path.stem
    if path.suffix.lower() == ".graphml":
        import networkx as nx

        try:
            parsed = nx.read_graphml(path)
        except Exception as exc:  # networkx raises several parser error types
            raise GraphFormatError(f"{path} is not valid GraphML: {exc}") from None
        try:
            return from_networkx(parsed, name=name)
        except InvalidGraphError as exc:
            raise GraphFormatError(f"{path}: {exc}") from None
    rows = _rows(path)
    header = [c.strip().lower() for c in rows[0]]
    if {"source", "target"} <= set(header):
        return _read_edge_list(rows, path, name, directed)
    first_column = [r[0].strip() for r in rows[1:]]
    if len(rows[0]) > 1 and (rows[0][0].strip() == "" or first_column == [c.strip() for c in rows[0][1:]]):
        return _read_matrix(rows, path, name)
    raise GraphFormatError(
        f"{path} is neither a matrix CSV (node names as first row and first column) nor an edge list "
        "(header with 'source' and 'target' columns)"
    )


def write_matrix_csv(graph: Graph, path) -> Path:
    """Write a matrix CSV: node names as the first row and column, rows = sources.

    Every cell is written (0.0 for no edge) with ``repr`` precision, so :func:`read_graph` gives
    the weights back exactly. The file appears only when complete (atomic write). Roles are not
    stored; use :func:`write_graphml` to keep them.

    Parameters
    ----------
    graph : Graph
        The graph (dense: ``n x n`` cells are written).
    path : str or os.PathLike
        The file to write; an existing one is replaced.

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> import topokit
    >>> g = topokit.from_numpy([[0, 2], [1, 0]], nodes=("a", "b"))
    >>> path = topokit.write_matrix_csv(g, "pair.csv")
    >>> path.read_text().splitlines()
    [',a,b', 'a,0.0,2.0', 'b,1.0,0.0']
    >>> topokit.read_graph(path).weight("a", "b")
    2.0
    """
    dense = graph.adjacency.toarray()
    with atomic_path(path) as tmp, tmp.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["", *graph.nodes])
        for name, row in zip(graph.nodes, dense):
            writer.writerow([name, *(repr(float(x)) for x in row)])
    return Path(path)


def write_edge_list_csv(graph: Graph, path) -> Path:
    """Write an edge-list CSV ``source,target,weight``, one line per edge in row-major order.

    An undirected graph writes each edge once (``source <= target`` in node order). Weights have
    ``repr`` precision; the write is atomic. Isolated nodes and roles are not stored (use
    :func:`write_graphml` to keep them).

    Parameters
    ----------
    graph : Graph
        The graph.
    path : str or os.PathLike
        The file to write; an existing one is replaced.

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> import topokit
    >>> g = topokit.from_numpy([[0, 2], [1, 0]], nodes=("a", "b"))
    >>> topokit.write_edge_list_csv(g, "edges.csv").read_text().splitlines()
    ['source,target,weight', 'a,b,2.0', 'b,a,1.0']
    """
    src, dst, w = graph.edges()
    with atomic_path(path) as tmp, tmp.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(EDGE_LIST_HEADER)
        for s, t, x in zip(src, dst, w):
            writer.writerow([graph.nodes[s], graph.nodes[t], repr(float(x))])
    return Path(path)


def write_graphml(graph: Graph, path) -> Path:
    """Write GraphML with ``weight`` on edges and ``role`` on nodes (atomic write).

    Written by :func:`networkx.write_graphml` from :func:`~topokit.to_networkx`; :func:`read_graph`
    reads it back with the same nodes, weights and roles.

    Parameters
    ----------
    graph : Graph
        The graph.
    path : str or os.PathLike
        The file to write (conventionally ``.graphml``); an existing one is replaced.

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> import topokit
    >>> g = topokit.from_numpy([[0, 2], [1, 0]], nodes=("a", "b"), roles=("sensory", "motor"))
    >>> back = topokit.read_graph(topokit.write_graphml(g, "pair.graphml"))
    >>> back.roles, back.weight("a", "b")
    (('sensory', 'motor'), 2.0)
    """
    import networkx as nx

    with atomic_path(path) as tmp:
        nx.write_graphml(to_networkx(graph), tmp)
    return Path(path)
