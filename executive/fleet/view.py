"""The fleet's live page, served: every vehicle on one map in its own colour (route, track, state, position, a
link to its own live view) and a timeline of every allocation, re-allocation, pause and drop-out.

The coordinator gives a callable that returns the fleet's document (its shape: FLEET.md, and the fake one of
tests/executive/fleet/test_fleet_view.py); it is called in the view's own thread, once for each request, so it must only
read what the coordinator keeps (under the coordinator's lock, if it keeps one). The page asks for it every second.

Like the onboard API (executive.api.server): aiohttp, in its own thread and event loop; beyond loopback it needs a
token (``Authorization: Bearer TOKEN`` for the document; the page and its files hold no data and need none), and
it may be served over TLS (an ``ssl.SSLContext``, executive.api.tls.server_context).

Routes: ``GET /`` (the page), ``GET /fleet/{name}`` (its script and style), ``GET /api/v1/fleet`` (the document).
"""

from __future__ import annotations

import hmac
import json
import logging
import math
import ssl
from collections.abc import Callable
from typing import Any

from aiohttp import web

from executive.api.fields import Bind
from executive.api.site import SiteThread, open_site
from executive.fleet import page

log = logging.getLogger("bt_exec.fleet.view")

DOCUMENT = "/api/v1/fleet"
# Each vehicle's colour by its index in the fleet file (matplotlib's tab10, told apart by most colour-blind eyes
# better than a rainbow); the page falls back on the same when a vehicle's document has no "color".
PALETTE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22",
           "#17becf")


def colour(index: int) -> str:
    """The colour of the vehicle at ``index`` (its position in the fleet file)."""
    return PALETTE[index % len(PALETTE)]


class FleetView(SiteThread):
    """Serves GET / (the page), GET /api/v1/fleet (the document ``document()`` returns) and the page's assets, with
    aiohttp in its own thread: ``start()`` returns its address once it listens, ``stop()`` ends it."""

    thread_name = "fleet-view"
    what = "the fleet's page"

    def __init__(self, document: Callable[[], dict[str, Any]], bind: Bind, token: str | None = None,
                 tls: ssl.SSLContext | None = None) -> None:
        if not bind.loopback and token is None:
            raise ValueError("a fleet page that listens beyond loopback needs a token")
        super().__init__()
        self.document, self.bind, self.token, self.tls = document, bind, token, tls
        self.requests_served = 0
        self.internal_errors = 0

    async def _listen(self, runner: web.AppRunner) -> None:
        url = await open_site(runner, self.bind, self.tls)
        self.url = url if url.startswith("unix:") else url + "/"
        if self.bind.unix is None and self.tls is None and not self.bind.loopback:
            log.warning("the fleet's page on %s without TLS: its token crosses the network in clear", self.url)
        log.info("the fleet's page on %s", self.url)

    def _app(self) -> web.Application:
        app = web.Application(middlewares=[self._guard])
        app.router.add_get("/", self._page)
        app.router.add_get("/fleet/{name}", self._asset)
        app.router.add_get(DOCUMENT, self._document)
        return app

    def _authorised(self, request: web.Request) -> bool:
        if self.token is None:
            return True
        given = request.headers.get("Authorization", "").removeprefix("Bearer ").strip()
        return hmac.compare_digest(given.encode(), self.token.encode())

    @web.middleware
    async def _guard(self, request: web.Request, handler: Any) -> web.StreamResponse:
        self.requests_served += 1
        if request.path == DOCUMENT and not self._authorised(request):
            return _error(401, "a valid token is needed (Authorization: Bearer TOKEN)")
        try:
            response: web.StreamResponse = await handler(request)
            return response
        except web.HTTPException as exc:
            return _error(exc.status, exc.reason)
        except Exception:  # the coordinator's document failed: logged, answered, the page asks again
            self.internal_errors += 1
            log.exception("internal error in the fleet's page on %s %s", request.method, request.path)
            return _error(500, "internal error (logged)")

    async def _page(self, request: web.Request) -> web.Response:
        return web.Response(text=page.asset("index.html"), content_type="text/html",
                            headers={"Cache-Control": "no-cache"})

    async def _asset(self, request: web.Request) -> web.Response:
        name = request.match_info["name"]
        if name not in page.ASSETS:
            return _error(404, f"no {name}")
        return web.Response(text=page.asset(name), content_type=page.ASSETS[name],
                            headers={"Cache-Control": "no-cache"})

    async def _document(self, request: web.Request) -> web.Response:
        text = json.dumps(_clean(self.document()), default=str)
        response = web.Response(text=text, content_type="application/json", headers={"Cache-Control": "no-store"})
        if "gzip" in request.headers.get("Accept-Encoding", "") and len(text) > 1024:
            response.enable_compression()
        return response


def _clean(value: Any) -> Any:
    """JSON that a browser parses: NaN and infinities (an unknown altitude) as null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    return value


def _error(status: int, message: str) -> web.Response:
    return web.json_response({"error": message}, status=status)
