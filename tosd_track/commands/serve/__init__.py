"""``tosd-track serve``: a local web page to pick the target with the mouse, watch it tracked,
correct it and export what ``track`` writes; its JSON API under ``/api/`` (docs/serve.md).

``inputs`` (what may be opened: paths inside INPUT only, network streams), ``jobs`` (tracking
threads), ``export`` (the files written into ``--out``), ``app`` (the API), ``server`` (HTTP,
Ctrl-C) and ``static/`` (the page, its script and style, served by us: no CDN).
"""

from __future__ import annotations

from .server import make_server, serve

__all__ = ["make_server", "serve"]
