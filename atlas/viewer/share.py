"""A view as a link: the panel's state in the URL's query string, read back when a tab opens it.

``http://127.0.0.1:8080/?source=net46&threshold=0.1&color_by=division&selected=MOp&hidden=CP,ACB
&hemisphere=right&initialCameraPosition=21.3,-35.5,23.7&...``. The camera travels under viser's own
parameter names (``initialCameraPosition``, ``initialCameraLookAt``, ``initialCameraUp`` and
``initialCameraFov`` in radians, which viser's page reads as it loads), the rest is applied by the
server when the tab connects.

viser hands the server no page URL, so the tab is asked for it: a line of JavaScript (viser's
``RunJavascriptMessage``, sent on the tab's own connection) copies ``window.location.search`` into
the tab's localStorage under a key of its own, and :class:`viser.LocalStorageHandle` reads it back.
Both go through viser internals (the message class and the ``viser-user:`` key prefix of its
localStorage handle); the browser test ``test_a_link_restores_the_view`` fails if they change.
"""

from __future__ import annotations

import json
import math
from urllib.parse import parse_qsl, urlencode

from topokit.errors import ConstraintError

FIELDS = {"source": str, "height": float, "community": int, "rank": int, "seed": int, "color_by": str,
          "meshes": bool, "centroids": bool, "edges": bool, "threshold": float, "hemisphere": str,
          "selected": str, "hidden": list}
CAMERA_PARAMS = {"position": "initialCameraPosition", "look_at": "initialCameraLookAt", "up": "initialCameraUp",
                 "fov": "initialCameraFov"}
POSE = ("position", "look_at", "up")  # a link's camera needs these three; its fov is optional
STORAGE_PREFIX = "viser-user:"  # viser's LocalStorageHandle keeps its keys under this prefix
TRUE, FALSE = ("1", "true", "yes", "on"), ("0", "false", "no", "off")


def to_query(state: dict) -> str:
    """The query string (no ``?``) of a saved view (:func:`atlas.viewer.gui.view_state`).

    Parameters
    ----------
    state : dict
        The panel's choices (:data:`FIELDS`; None values are left out) and optionally ``camera``,
        a dict of ``position``, ``look_at`` and ``up`` triples and optionally ``fov`` (radians).

    Returns
    -------
    str
        URL-encoded ``key=value`` pairs; lists are comma-separated, booleans ``1`` / ``0``.

    Examples
    --------
    >>> to_query({"source": "net46", "threshold": 0.1, "edges": False, "hidden": ["CP", "ACB"], "selected": None})
    'source=net46&edges=0&threshold=0.1&hidden=CP%2CACB'
    """
    pairs = []
    for key, kind in FIELDS.items():
        value = state.get(key)
        if value is None:
            continue
        if kind is bool:
            value = int(bool(value))
        elif kind is list:
            value = ",".join(value)
        pairs.append((key, f"{value:.6g}" if isinstance(value, float) else str(value)))
    for key, param in CAMERA_PARAMS.items():
        if key in (state.get("camera") or {}):
            value = state["camera"][key]
            pairs.append((param, ",".join(f"{float(x):.6g}" for x in (value if key in POSE else [value]))))
    return urlencode(pairs)


def from_query(query: str) -> dict:
    """A saved view from a query string: the inverse of :func:`to_query`. Other parameters (viser's
    own, such as ``darkMode``) are ignored.

    Parameters
    ----------
    query : str
        The query string, with or without the leading ``?``.

    Returns
    -------
    dict
        The state, values typed as :data:`FIELDS`, and ``camera`` when the link carries its
        position, look-at and up (and its ``fov`` when the link has one).

    Raises
    ------
    ConstraintError
        When a value is not of its field's type (naming the parameter).

    Examples
    --------
    >>> from_query("?source=net46&edges=0&threshold=0.1&hidden=CP%2CACB&darkMode=1")
    {'source': 'net46', 'edges': False, 'threshold': 0.1, 'hidden': ['CP', 'ACB']}
    """
    state: dict = {}
    camera = {}
    params = {v: k for k, v in CAMERA_PARAMS.items()}
    for key, text in parse_qsl(query.lstrip("?"), keep_blank_values=True):
        if key in FIELDS:
            state[key] = _typed(key, text, FIELDS[key])
        elif key in params:
            camera[params[key]] = _numbers(key, text, 3 if params[key] in POSE else 1)
    if all(key in camera for key in POSE):
        state["camera"] = {**camera, **({"fov": camera["fov"][0]} if "fov" in camera else {})}
    return state


def _typed(key: str, text: str, kind):
    if kind is list:
        return [part for part in text.split(",") if part]
    if kind is bool:
        if text.lower() not in TRUE + FALSE:
            raise ConstraintError(f"link parameter {key} must be 1 or 0, got {text!r}")
        return text.lower() in TRUE
    try:
        return kind(text)
    except ValueError:
        raise ConstraintError(f"link parameter {key} must be {'an integer' if kind is int else 'a number'}, "
                              f"got {text!r}") from None


def _numbers(key: str, text: str, n: int) -> tuple[float, ...]:
    try:
        values = tuple(float(x) for x in text.split(","))
    except ValueError:
        values = ()
    if len(values) != n or not all(map(math.isfinite, values)):
        raise ConstraintError(f"link parameter {key} must be " + ("three numbers x,y,z" if n == 3 else "a number") +
                              f", got {text!r}")
    return values


def _run_javascript(client, source: str) -> None:
    from viser._messages import RunJavascriptMessage

    client._websock_connection.queue_message(RunJavascriptMessage(source=source))


def page_query(client, timeout: float = 5.0) -> str:
    """The query string of the page a viser client (a browser tab) was opened at, ``""`` when it has
    none or the tab does not answer within ``timeout`` seconds."""
    key = f"topokit-query-{client.client_id}"
    _run_javascript(client, f"localStorage.setItem({json.dumps(STORAGE_PREFIX + key)}, window.location.search);")
    try:
        value = client.local_storage.get_item(key, timeout=timeout)
    except (RuntimeError, TimeoutError):
        return ""
    client.local_storage.remove_item(key)
    return value or ""


def show_in_address_bar(client, query: str) -> None:
    """Put ``?query`` in the tab's address bar (no reload), so the address itself is the link."""
    _run_javascript(client, f"history.replaceState(null, '', '?' + {json.dumps(query)});")
