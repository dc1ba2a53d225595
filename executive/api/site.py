"""Where an aiohttp app in its own thread listens: a unix socket, or TCP (with TLS, HTTPS), and the URL it got."""

from __future__ import annotations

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
