"""The checker that collects every problem of a file, so that one run reports them all, each at its line."""

from __future__ import annotations

from typing import Any

from executive.schema.ports import Port, PortError
from executive.schema.yaml_source import Loc, Located, Problems, SchemaError


class Checker:
    def __init__(self) -> None:
        self.errors: list[SchemaError] = []

    def error(self, loc: Loc | str, message: str) -> None:
        self.errors.append(SchemaError(loc, message))

    def setting(self, v: dict[str, Located], port: Port) -> Any:
        """The setting ``port`` names in the mapping ``v``, held to the port: its value, or the port's default
        (missing, or with the error noted at its line)."""
        if port.name not in v:
            return port.default
        try:
            return port.check(v[port.name].value)
        except PortError as exc:
            self.error(v[port.name].loc, str(exc))
            return port.default

    def mapping(self, node: Located, what: str, allowed: dict[str, str], required: tuple[str, ...] | list[str] = (),
                ) -> bool:
        """Check ``node`` is a map; report unknown and missing keys. False if it is not a map or lacks a key."""
        if not node.is_map:
            self.error(node.loc, f"{what} must be a mapping with keys: {', '.join(allowed)}")
            return False
        for key, loc in node.key_locs.items():
            if key not in allowed:
                self.error(loc, f"unknown key {key!r} in {what}; expected one of: {', '.join(allowed)}")
        ok = True
        for key in required:
            if key not in node.value:
                self.error(node.loc, f"{what} needs key {key!r} ({allowed[key]})")
                ok = False
        return ok

    def raise_if_any(self) -> None:
        if self.errors:
            raise Problems(self.errors)
