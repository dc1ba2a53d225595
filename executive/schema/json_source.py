"""JSON with the line of every object, so errors in a ``.plan`` or GeoJSON file name their line."""

from __future__ import annotations

import json
import json.decoder
import json.scanner
from pathlib import Path
from typing import Any

from executive.schema.yaml_source import SchemaError


class JsonObject(dict[str, Any]):
    """A JSON object that knows the line it starts on."""

    line = 0


def load_json(path: Path, text: str) -> Any:
    """Parse ``text``; raises :class:`SchemaError` at ``file:line:col`` for text that is not JSON."""
    decoder = json.JSONDecoder()

    def parse_object(s_and_end: tuple[str, int], *args: Any, **kwargs: Any) -> tuple[JsonObject, int]:
        s, end = s_and_end
        pairs, new_end = json.decoder.JSONObject(s_and_end, *args, **kwargs)  # type: ignore[attr-defined]
        obj = JsonObject(pairs)
        obj.line = s.count("\n", 0, end) + 1
        return obj, new_end

    # The pure-Python scanner calls the decoder's parse_object; the C one does not.
    decoder.parse_object = parse_object  # type: ignore[attr-defined]
    decoder.scan_once = json.scanner.py_make_scanner(decoder)  # type: ignore[attr-defined]
    try:
        return decoder.decode(text)
    except json.JSONDecodeError as exc:
        hint = ""
        if "//" in text or "/*" in text:
            hint = "; JSON has no comments (QGroundControl writes and reads plain JSON): remove the // comment"
        raise SchemaError(f"{path}:{exc.lineno}:{exc.colno}", f"not valid JSON: {exc.msg}{hint}") from None


def where(path: Path, node: Any, json_path: str) -> str:
    line = getattr(node, "line", 0)
    return f"{path}:{line}: {json_path}" if line else f"{path}: {json_path}"
