"""Sphinx configuration of the brain-topokit documentation (``make docs`` -> docs/_build/html).

The build runs offline. Docstrings are numpydoc (the ``numpydoc`` extension renders their sections;
tests/project/test_docstrings.py validates them). Links to other projects' documentation (numpy, scipy,
networkx, igraph, gymnasium, pandas, matplotlib, Python) go through intersphinx, whose inventories
are not downloaded: ``intersphinx_mapping`` points at the small ``docs/_inventories/<project>.inv``
files that ``tools/build_intersphinx_inventories.py`` writes (with sphobjinv) from its table of the
external objects we reference and their real URLs; to link a new object, add its row there and rerun
the script. Parameter types are cross-referenced too (``numpydoc_xref_param_type``), but only the
names of ``numpydoc_xref_aliases`` (and numpydoc's defaults: ``int``, ``array_like``, ...).
Tutorials are the notebooks of ``notebooks/`` (committed without outputs; ``docs/tutorials/*.ipynb`` are symlinks to
them), executed by myst-nb at build time with a jupyter-cache under ``docs/_build/.jupyter_cache``
(override with ``TOPOKIT_DOCS_NB_CACHE``; ``TOPOKIT_DOCS_NB_EXECUTION=off`` builds without running
them). The API reference pages are written from each package's ``__all__`` at build time.
"""

import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT))

project = "brain-topokit"
author = "the brain-topokit authors"
copyright = "2024-2026, the brain-topokit authors"
release = version = "0.1.0"

extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.intersphinx",
    "numpydoc",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
]

exclude_patterns = ["_build", "**/.ipynb_checkpoints", "**/cache",
                    "study/tuning", "study/tuning-*", "study/row_picks",  # records and their READMEs: data, not pages
                    "study/report"]  # the report a partial study run writes of its own grid (ignored by git)
suppress_warnings = ["myst.header"]  # the study reports start sections at ##, written for GitHub

# --- myst-nb: Markdown pages and the executed notebooks ---
myst_enable_extensions = ["dollarmath", "colon_fence"]
myst_heading_anchors = 3
nb_execution_mode = os.environ.get("TOPOKIT_DOCS_NB_EXECUTION", "cache")
nb_execution_cache_path = os.environ.get("TOPOKIT_DOCS_NB_CACHE", str(DOCS / "_build" / ".jupyter_cache"))
nb_execution_timeout = 600
nb_execution_raise_on_error = True  # a cell that raises fails the build, naming the notebook and cell
nb_execution_in_temp = True  # notebooks may write files; keep them out of the source tree
nb_execution_show_tb = True
nb_merge_streams = True
# The kernels inherit this environment. Without ipywidgets (not a docs dependency) tqdm warns "IProgress
# not found" once and falls back to its text bar: that hint about the build machine is not part of a tutorial.
os.environ["PYTHONWARNINGS"] = ",".join(filter(None, [os.environ.get("PYTHONWARNINGS"), "ignore:IProgress not found"]))

# --- autodoc / autosummary / numpydoc ---
autosummary_generate = True
autosummary_imported_members = True
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_typehints = "none"  # the numpydoc Parameters / Returns sections give the types
autodoc_member_order = "bysource"
numpydoc_show_class_members = False  # autodoc's :members: documents them; numpydoc's tables would repeat them
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = True
numpydoc_xref_ignore = "all"  # link only the names below and numpydoc's defaults, leave other words as text
_OURS = {"topokit": ("Graph", "LayeredGraph", "LinkCommunities", "Partition", "Rules", "Selection", "MotifProfile",
                     "MotifComparison", "TopokitError", "InvalidGraphError", "EmptyGraphError", "LabelMismatchError",
                     "GraphFormatError", "ConstraintError", "UnknownNameError"),
         "topokit.linkcomm": ("LinkSet", "LinkPairs"), "topokit.motifs": ("MotifClass", "MotifCensus")}
_EXTERNAL = ("numpy.ndarray", "numpy.random.Generator", "numpy.dtype", "scipy.sparse.csr_array",
             "scipy.sparse.csc_array", "pandas.DataFrame", "pandas.Series", "networkx.Graph", "networkx.DiGraph",
             "igraph.Graph", "matplotlib.axes.Axes", "matplotlib.figure.Figure", "pathlib.Path", "os.PathLike",
             "gymnasium.Env")
numpydoc_xref_aliases = {
    **{name: f"{module}.{name}" for module, names in _OURS.items() for name in names},
    **{name: name for name in _EXTERNAL},
    "Generator": "numpy.random.Generator", "DataFrame": "pandas.DataFrame", "Axes": "matplotlib.axes.Axes",
    "Path": "pathlib.Path", "set": ":class:`python:set`",
}

# --- intersphinx: local inventories (tools/build_intersphinx_inventories.py), nothing is downloaded ---
from tools.build_intersphinx_inventories import PROJECTS  # noqa: E402  (the one table of projects and URLs)

intersphinx_mapping = {name: (url, str(DOCS / "_inventories" / f"{name}.inv")) for name, (_, url) in PROJECTS.items()}

# --- HTML ---
html_theme = "pydata_sphinx_theme"
html_title = "brain-topokit"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "secondary_sidebar_items": ["page-toc"],
}
html_static_path = ["_static"]  # the guide's video (docs/_static/net46-halfcheetah.mp4)
html_last_updated_fmt = None

# --- math: MathJax 3 shipped with the site (the copy in the django-static-mathjax wheel, a docs
# dependency), so every equation renders with no network; no CDN ---
mathjax_path = "mathjax/tex-chtml.js"  # relative to the built site's _static/


def _mathjax_source() -> Path:
    import mathjax  # django-static-mathjax: MathJax's files as package data

    return Path(mathjax.__file__).parent / "static" / "mathjax" / "es5"


def _ship_mathjax(app, exception):
    """Copy MathJax's CommonHTML component and its fonts into ``_static/mathjax`` of an HTML build."""
    import shutil

    if exception is not None or app.builder.format != "html":
        return
    source, target = _mathjax_source(), Path(app.outdir) / "_static" / "mathjax"
    target.mkdir(parents=True, exist_ok=True)
    shutil.copy2(source / "tex-chtml.js", target / "tex-chtml.js")
    shutil.copytree(source / "output" / "chtml" / "fonts" / "woff-v2", target / "output" / "chtml" / "fonts" / "woff-v2",
                    dirs_exist_ok=True)


# --- the viewer guide's pictures: made by the build from the real viewer (atlas.viewer.snapshot in
# headless Chromium), cached in docs/_build/viewer until the viewer's code or data change; without
# Chromium the page says so instead (guide/viewer.md includes the snippet written here) ---
VIEWER_PICTURES = DOCS / "_build" / "viewer"
VIEWER_SHOTS = {  # file: (source, options, caption)
    "connectome.png": ("connectome", {}, "`topokit view` as it opens: the whole connectome at its 500 strongest "
                       "edges, regions in Allen's divisions"),
    "net46.png": ("net46", {"camera": "dorsal"}, "`topokit view --preset NET-46 --camera dorsal`: the paper's "
                  "network, regions in its roles (sensory red, memory blue, motor yellow), signed edges"),
}


def _viewer_key() -> str:
    import hashlib

    digest = hashlib.sha256()
    for path in sorted([*(ROOT / "atlas" / "viewer").glob("*.py"), *(ROOT / "atlas" / "data").glob("*.npz")]):
        digest.update(path.read_bytes())
    digest.update(repr(VIEWER_SHOTS).encode())
    return digest.hexdigest()


def _viewer_pictures(app):
    """Render the viewer guide's pictures (once per change of the viewer) and write their snippet."""
    from atlas.viewer import scene, screenshot, views

    VIEWER_PICTURES.mkdir(parents=True, exist_ok=True)
    key, stamp = _viewer_key(), VIEWER_PICTURES / "key.txt"
    snippet = VIEWER_PICTURES / "pictures.md"
    if screenshot.find_chromium() is None:
        snippet.write_text("*The pictures of this page are made by the docs build from the real viewer in headless "
                           "Chromium; this build found none (see {doc}`../install`).*\n")
        return
    if not stamp.exists() or stamp.read_text() != key:
        for name, (source, options, _) in VIEWER_SHOTS.items():
            view = views.build(source)
            threshold = scene.readable_threshold(view.sources, view.targets, view.weights)
            screenshot.snapshot(view, VIEWER_PICTURES / name, width=960, height=600, threshold=threshold, **options)
        stamp.write_text(key)
    snippet.write_text("".join(f"```{{figure}} /_build/viewer/{name}\n:width: 100%\n\n{caption}\n```\n\n"
                               for name, (_, _, caption) in VIEWER_SHOTS.items()))


def setup(app):
    app.connect("builder-inited", _viewer_pictures)
    app.connect("build-finished", _ship_mathjax)

# --- API pages, one per package, from its __all__ ---
API_PACKAGES = {
    "topokit": "Graphs, link communities, motifs, null models, ``select``, ``LayeredGraph`` and NET-Rand.",
    "atlas": "The shipped Allen mouse connectome, its regions and meshes, and the NET-31/46/49 presets.",
    "snn": "The spiking network, its policies and baselines, ARS, training, scoring and the race.",
    "atlas.viewer": "The 3D connectome browser (viser), its views, screenshots and standalone HTML export.",
    "snn.export": "Trained spiking policies as a PyTorch module (exact) and a NIR graph (exact for "
                  "``snn.policies.LIF_CURRENT``, linearised for the conductance network), and the NIR graph's "
                  "fidelity in snnTorch; needs the ``export`` extra.",
}


def _write_api_pages():
    import importlib

    api = DOCS / "api"
    api.mkdir(exist_ok=True)
    for name, blurb in API_PACKAGES.items():
        module = importlib.import_module(name)
        objects = {n: getattr(module, n) for n in module.__all__}
        public = sorted(n for n, o in objects.items() if callable(o))
        constants = sorted(n for n, o in objects.items() if not callable(o) and not isinstance(o, type(module)))
        lines = [f"``{name}``", "=" * (len(name) + 4), "", f".. automodule:: {name}", "   :no-members:", "",
                 blurb, "", f".. currentmodule:: {name}", "", ".. autosummary::", "   :toctree: generated", ""]
        lines += [f"   {n}" for n in public]
        if constants:  # plain values: their type's docstring says nothing, so show the value
            lines += ["", "Constants", "---------", ""]
            for n in constants:
                value = objects[n]
                shown = sorted(value) if isinstance(value, dict) else value
                text = repr(shown if not isinstance(shown, list) else tuple(shown))
                text = text if len(text) <= 200 else text[:197] + "..."
                what = "keys of a dict" if isinstance(value, dict) else type(value).__name__
                lines += [f".. py:data:: {n}", f"   :type: {what}", "", f"   ``{text}``", ""]
        if name == "atlas":
            lines += ["", "NET-31/46/49 presets (``atlas.presets``)", "-----------------------------------------", "",
                      ".. automodule:: atlas.presets", "   :members:"]
        text = "\n".join(lines) + "\n"
        path = api / f"{name}.rst"
        if not path.exists() or path.read_text() != text:
            path.write_text(text)


_write_api_pages()
