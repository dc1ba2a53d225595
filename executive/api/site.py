"""Where an aiohttp app in its own thread listens: a unix socket, or TCP (with TLS, HTTPS), and the URL it got."""

from __future__ import annotations

import asyncio
import threading
from typing import Any

from aiohttp import web

from executive.api.fields import Bind


async def open_site(runner: web.AppRunner, bind: Bind, tls: Any = None) -> str:
    """Set ``runner`` up and listen at ``bind``; the URL it listens at (port 0 made the port it became), with no
    trailing slash: ``unix:PATH``, ``http://HOST:PORT`` or, with ``tls`` (an ssl.SSLContext), ``https://...``."""
    await runner.setup()
    site: web.BaseSite
    if bind.unix is not None:
        site = web.UnixSite(runner, bind.unix)
        await site.start()
        return f"unix:{bind.unix}"
    site = web.TCPSite(runner, bind.host, bind.port, ssl_context=tls)
    await site.start()
    server: Any = site._server  # an asyncio Server: its sockets say which port 0 became
    port = server.sockets[0].getsockname()[1] if server is not None and server.sockets else bind.port
    host = bind.host or "127.0.0.1"
    scheme = "https" if tls is not None else "http"
    return f"{scheme}://{host if ':' not in host else f'[{host}]'}:{port}"


class SiteThread:
    """An aiohttp app served in a thread of its own (its own event loop): ``start()`` returns ``url`` once it
    listens, or raises what stopped it (a port in use, a socket path not writable); ``stop()`` ends it.
    Subclasses give ``_app()``, ``_listen(runner)`` (:func:`open_site`, and ``url`` set) and, for what must end
    before the runner is cleaned up, ``_closing(loop)``."""

    thread_name = "site"
    what = "the site"  # for "... did not start"

    def __init__(self) -> None:
        self.url = ""
        self._loop: asyncio.AbstractEventLoop | None = None
        self._thread: threading.Thread | None = None
        self._ready = threading.Event()
        self._failed: BaseException | None = None

    def start(self, timeout_s: float = 10.0) -> str:
        self._thread = threading.Thread(target=self._run, name=self.thread_name, daemon=True)
        self._thread.start()
        if not self._ready.wait(timeout_s):
            raise RuntimeError(f"{self.what} did not start")
        if self._failed is not None:
            raise self._failed
        return self.url

    def stop(self) -> None:
        loop = self._loop
        if loop is not None and loop.is_running():
            loop.call_soon_threadsafe(loop.stop)
        if self._thread is not None:
            self._thread.join(5)

    def _app(self) -> web.Application:
        raise NotImplementedError

    async def _listen(self, runner: web.AppRunner) -> None:
        raise NotImplementedError

    def _closing(self, loop: asyncio.AbstractEventLoop) -> None:
        """Run on ``loop`` once it has stopped, before the runner is cleaned up."""

    def _run(self) -> None:
        loop = asyncio.new_event_loop()
        self._loop = loop
        asyncio.set_event_loop(loop)
        runner = web.AppRunner(self._app(), access_log=None, handle_signals=False)
        try:
            loop.run_until_complete(self._listen(runner))
        except BaseException as exc:  # a port in use, a socket path not writable
            self._failed = exc
            self._ready.set()
            loop.close()
            return
        self._ready.set()
        try:
            loop.run_forever()
        finally:
            self._closing(loop)
            loop.run_until_complete(runner.cleanup())
            loop.close()
