"""The documentation site: ``sphinx -W --keep-going`` builds every page of docs/ (user guide, the
notebooks of notebooks/ as executed tutorials, the study reports, the API reference) into a temporary
folder without a warning; every relative link and image of every built page resolves to a file and
every in-page anchor exists; every tutorial page carries a figure; in headless Chromium the index and a
tutorial page load their images with a non-zero size. A notebook cell that raises fails the build with
the notebook and the cell named.

The tutorials run through myst-nb's jupyter-cache in docs/_build/.jupyter_cache, the one ``make docs``
uses: the first build executes them (about a minute on 2 cores), later builds of unchanged notebooks
take them from the cache (the whole build then takes about 15 s)."""

import os
import subprocess
import sys
import textwrap
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import nbformat
import pytest

from tests.support.paths import ROOT

pytestmark = [pytest.mark.slow, pytest.mark.timeout(900)]
pytest.importorskip("sphinx", reason="needs the docs extra: pip install -e '.[docs]'")
pytest.importorskip("myst_nb", reason="needs the docs extra: pip install -e '.[docs]'")
pytest.importorskip("pydata_sphinx_theme", reason="needs the docs extra: pip install -e '.[docs]'")

DOCS = ROOT / "docs"
TUTORIALS = sorted(p.stem for p in (ROOT / "notebooks").glob("*.ipynb"))


def _sphinx(src: Path, out: Path, env=None) -> subprocess.CompletedProcess:
    # no MPLBACKEND: `topokit` run in-process by other tests sets it to Agg, and the kernels would inherit it
    # (no inline figures on the tutorial pages)
    inherited = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    environ = {**inherited, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]), **(env or {})}
    return subprocess.run([sys.executable, "-m", "sphinx", "-b", "html", "-W", "--keep-going", "-E", "-q", str(src), str(out)],
                          capture_output=True, text=True, env=environ, cwd=ROOT, timeout=840)


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("docs") / "html"
    result = _sphinx(DOCS, out)
    assert result.returncode == 0, f"sphinx failed:\n{result.stdout[-3000:]}\n{result.stderr[-6000:]}"
    warnings = [line for line in result.stderr.splitlines() if ": WARNING:" in line or ": ERROR:" in line]
    if warnings:  # -W already makes them fail the build; the kernels' own log lines are not Sphinx's
        pytest.fail("sphinx wrote warnings:\n" + "\n".join(warnings[:40]))
    return out


class _Page(HTMLParser):
    def __init__(self):
        super().__init__()
        self.links, self.images, self.scripts, self.ids = [], [], [], set()

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if attrs.get("id"):
            self.ids.add(attrs["id"])
        if tag == "a" and attrs.get("name"):
            self.ids.add(attrs["name"])
        for key in ("href", "src"):
            if attrs.get(key) and tag in ("a", "link", "img", "script"):
                (self.images if tag == "img" else self.links).append(attrs[key])
        if tag == "script" and attrs.get("src"):
            self.scripts.append(attrs["src"])


def _parse(path: Path) -> _Page:
    page = _Page()
    page.feed(path.read_text(encoding="utf-8"))
    return page


def _local(url: str):
    """(path, fragment) of a relative URL, None for an external or special one."""
    parts = urlsplit(url)
    if parts.scheme or parts.netloc or url.startswith(("mailto:", "javascript:", "data:")):
        return None
    return unquote(parts.path), parts.fragment


def test_pages_built(site):
    for page in ["index", "getting-started", "reproduction", "study/report", "guide/index",
                 "guide/linkcomm", "guide/motifs", "guide/viewer", "guide/scoring", "api/topokit", "api/atlas", "api/snn",
                 "api/generated/topokit.link_communities", "api/generated/snn.score", "api/generated/atlas.load_connectome",
                 *(f"tutorials/{t}" for t in TUTORIALS)]:
        assert (site / f"{page}.html").is_file(), f"{page}.html was not built"
    # the README sections are included, not left as directives
    assert "partition density" in (site / "guide" / "linkcomm.html").read_text().lower()
    assert "{include}" not in (site / "guide" / "scoring.html").read_text()
    assert "2468.18 ± 962.36" in (site / "reproduction.html").read_text()  # Table 1 (the paper's NET-46 cell) from the study report


def test_no_broken_internal_links(site):
    pages = sorted(p for p in site.rglob("*.html") if "_static" not in p.relative_to(site).parts)  # theme templates
    assert len(pages) > 50
    parsed = {p: _parse(p) for p in pages}
    broken = []
    for path, page in parsed.items():
        for url in page.links + page.images:
            local = _local(url)
            if local is None:
                continue
            target_path, fragment = local
            target = (path.parent / target_path).resolve() if target_path else path
            if target.is_dir():
                target = target / "index.html"
            if not target.is_file():
                broken.append(f"{path.relative_to(site)}: {url}")
            elif fragment and target.suffix == ".html" and target in parsed and fragment not in parsed[target].ids:
                broken.append(f"{path.relative_to(site)}: {url} (no anchor #{fragment})")
    assert not broken, "broken internal links:\n" + "\n".join(broken[:40])


def test_external_references_link_to_their_projects(site):
    """Intersphinx from docs/_inventories: a :class:`numpy.random.Generator` or :class:`networkx.DiGraph` in a
    docstring, and a numpydoc parameter type such as ``scipy.sparse`` array, become links to those projects' pages."""
    expected = {
        "api/generated/topokit.null_graphs.html":
            "https://numpy.org/doc/stable/reference/random/generator.html#numpy.random.Generator",
        "api/generated/topokit.to_networkx.html":
            "https://networkx.org/documentation/stable/reference/classes/digraph.html#networkx.DiGraph",
        "api/generated/topokit.Graph.html":
            "https://docs.scipy.org/doc/scipy/reference/generated/scipy.sparse.csr_array.html#scipy.sparse.csr_array",
    }
    for page, url in expected.items():
        assert url in _parse(site / page).links, f"{page}: no link to {url}"


@pytest.mark.parametrize("name", TUTORIALS)
def test_tutorial_has_figures(site, name):
    path = site / "tutorials" / f"{name}.html"
    images = [_local(src) for src in _parse(path).images]
    files = [(path.parent / p).resolve() for p, _ in filter(None, images)]
    pngs = [f for f in files if f.suffix in (".png", ".svg", ".jpg") and f.is_file() and f.stat().st_size > 1000]
    assert pngs, f"{name}: no figure on the tutorial page"
    text = path.read_text()
    assert "Traceback" not in text, f"{name}: an error output on the page"
    assert "IProgress not found" not in text, f"{name}: tqdm's hint about the docs machine (no ipywidgets) on the page"


CHROMIUM = None
try:
    from atlas.viewer.screenshot import find_chromium

    CHROMIUM = find_chromium()
except ImportError:  # pragma: no cover
    pass


@pytest.mark.browser
@pytest.mark.skipif(CHROMIUM is None, reason="needs a system Chromium (Debian: apt-get install chromium)")
def test_images_load_in_chromium(site):
    pytest.importorskip("playwright", reason="needs playwright")
    from atlas.viewer.screenshot import headless_page

    script = "Array.from(document.images).map(i => [i.currentSrc || i.src, i.complete, i.naturalWidth, i.naturalHeight])"
    for page, least in [("index.html", 0), ("guide/motifs.html", 1), ("tutorials/pipeline.html", 1)]:
        requests = []
        with headless_page((site / page).as_uri(), on_request=requests.append) as tab:
            tab.wait_for_load_state("load")
            images = tab.evaluate(script)
            title = tab.title()
        assert "brain-topokit" in title, f"{page}: title {title!r}"
        assert len(images) >= least, f"{page}: {len(images)} images"
        bad = [src for src, complete, w, h in images if not (complete and w > 0 and h > 0)]
        assert not bad, f"{page}: images that did not load: {bad}"
        outside = [u for u in requests if not u.startswith(("file:", "data:", "blob:"))]
        assert not outside, f"{page}: requests outside the built site: {outside[:5]}"


MATH_PAGE = "api/generated/topokit.link_communities.html"  # Eq. 1-3 in its docstring


def test_math_is_rendered_by_the_mathjax_shipped_with_the_site(site):
    """No CDN: the page loads ``_static/mathjax/tex-chtml.js`` of the site itself, which is there with its fonts."""
    text = (site / MATH_PAGE).read_text()
    assert r"\frac{a_i \cdot a_j}" in text  # the equation, as MathJax's input
    scripts = [s for s in _parse(site / MATH_PAGE).scripts if "mathjax" in s.lower() or "tex-" in s]
    assert scripts and not any(s.startswith(("http:", "https:", "//")) for s in scripts), scripts
    assert (site / "_static" / "mathjax" / "tex-chtml.js").stat().st_size > 500_000
    assert any((site / "_static" / "mathjax" / "output" / "chtml" / "fonts" / "woff-v2").glob("MathJax_Main-*.woff"))


@pytest.mark.browser
@pytest.mark.skipif(CHROMIUM is None, reason="needs a system Chromium (Debian: apt-get install chromium)")
def test_equations_render_offline_in_chromium(site):
    """Opened from disk with every request outside the site counted: the equations become MathJax's
    rendered elements, and no raw ``\\[`` is left in the visible text."""
    pytest.importorskip("playwright", reason="needs playwright")
    from atlas.viewer.screenshot import headless_page

    requests = []
    with headless_page((site / MATH_PAGE).as_uri(), on_request=requests.append) as tab:
        tab.wait_for_load_state("load")
        tab.wait_for_function("document.querySelectorAll('mjx-container').length > 0", timeout=30_000)
        rendered = tab.evaluate("document.querySelectorAll('mjx-container').length")
        visible = tab.evaluate("document.body.innerText")
    assert rendered >= 2
    assert "\\[" not in visible and "\\frac" not in visible
    outside = [u for u in requests if not u.startswith(("file:", "data:", "blob:"))]
    assert not outside, f"requests outside the built site: {outside[:5]}"


def test_raising_cell_fails_the_build_naming_it(tmp_path):
    """A docs build with a notebook whose second cell raises stops with the notebook and cell named."""
    src = tmp_path / "src"
    src.mkdir()
    conf = (DOCS / "conf.py").read_text().split("# --- autodoc")[0]  # the myst-nb settings, no API pages
    (src / "conf.py").write_text(conf.replace('DOCS / "_build" / ".jupyter_cache"', 'DOCS / "_cache"'))
    (src / "index.md").write_text("# Test\n\n```{toctree}\nbad\n```\n")
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("x = 1"),
                                         nbformat.v4.new_code_cell("raise ValueError('cell two is broken')")])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(nb, src / "bad.ipynb")
    result = _sphinx(src, tmp_path / "html", env={"TOPOKIT_DOCS_NB_CACHE": str(tmp_path / "cache")})
    assert result.returncode != 0
    output = result.stdout + result.stderr
    assert "bad.ipynb" in output and "cell two is broken" in output, textwrap.shorten(output, 3000)
