"""JSON with the line of every object, so errors in a ``.plan`` or GeoJSON file name their line."""

from __future__ import annotations

import json
import json.decoder
import json.scanner
from pathlib import Path
from typing import Any

from executive.schema.yaml_source import SchemaError


class JsonObject(dict[str, Any]):
    """A JSON object that knows the line it starts on, and the line of each of its keys."""

    line = 0
    _text = ""
    _span = (0, 0)

    def key_line(self, key: str) -> int:
        """The line where ``key`` of this object (not of one inside it) is written; the object's own if unknown."""
        text, (i, end) = self._text, self._span
        depth, quoted = 0, f'"{key}"'
        while i < end:
            c = text[i]
            if c == '"':
                close = _string_end(text, i)
                if depth == 0 and text[i:close + 1] == quoted and text[close + 1:end].lstrip().startswith(":"):
                    return text.count("\n", 0, i) + 1
                i = close
            elif c in "{[":
                depth += 1
            elif c in "}]":
                depth -= 1
            i += 1
        return self.line


def _string_end(text: str, start: int) -> int:
    """The index of the quote that closes the JSON string opening at ``start``."""
    i = start + 1
    while i < len(text) and text[i] != '"':
        i += 2 if text[i] == "\\" else 1
    return i


def load_json(path: Path, text: str) -> Any:
    """Parse ``text``; raises :class:`SchemaError` at ``file:line:col`` for text that is not JSON."""
    decoder = json.JSONDecoder()

    def parse_object(s_and_end: tuple[str, int], *args: Any, **kwargs: Any) -> tuple[JsonObject, int]:
        s, end = s_and_end
        pairs, new_end = json.decoder.JSONObject(s_and_end, *args, **kwargs)  # type: ignore[attr-defined]
        obj = JsonObject(pairs)
        obj.line = s.count("\n", 0, end) + 1
        obj._text, obj._span = s, (end, new_end - 1)  # inside the braces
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


def where(path: Path, node: Any, json_path: str, key: str | None = None) -> str:
    """``file:line: json.path`` of ``node`` (an object from load_json), or of its ``key`` where given."""
    line = node.key_line(key) if key is not None and isinstance(node, JsonObject) else getattr(node, "line", 0)
    return f"{path}:{line}: {json_path}" if line else f"{path}: {json_path}"
