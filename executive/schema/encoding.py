"""Text that is not UTF-8, told by its bytes: what a file's reader says instead of a codec's error (PoI files,
mission and tree YAML)."""

from __future__ import annotations


def other_encoding(data: bytes) -> tuple[str, int] | None:
    """(the encoding, the line of the first byte UTF-8 cannot take) of text that is not UTF-8, or None.

    UTF-16 (a spreadsheet's "Unicode text") is told by its byte-order mark or by the zero byte beside every
    ASCII letter; Windows-1252 / Latin-1 (Excel's plain CSV on Windows) by being ASCII text but for a few
    bytes above 127."""
    if data[:2] in (b"\xff\xfe", b"\xfe\xff"):
        codec = "utf-16"
    elif len(data) >= 8 and data[1:64:2].count(0) >= 0.9 * len(data[1:64:2]):
        codec = "utf-16-le"
    elif len(data) >= 8 and data[0:64:2].count(0) >= 0.9 * len(data[0:64:2]):
        codec = "utf-16-be"
    else:
        codec = ""
    if codec:
        try:
            text = data.decode(codec)
        except UnicodeDecodeError:
            text = ""
        if text and sum(c.isprintable() or c in "\r\n\t\ufeff" for c in text) >= 0.98 * len(text):
            return "UTF-16", 1
    if b"\x00" in data:
        return None
    ascii_text = sum(32 <= b < 127 or b in (9, 10, 13) for b in data)
    if ascii_text < 0.9 * len(data):
        return None
    try:
        data.decode("utf-8")
        return None
    except UnicodeDecodeError as exc:
        return "Windows-1252 or Latin-1", data[:exc.start].count(b"\n") + 1
