"""MAVLink 2 message signing: the key, and what the link's signing dropped.

The signing itself is pymavlink's (``MAVLinkSigning``: SHA-256 over the key and
the frame, a 48-bit timestamp per stream against replay). With a key, every
message sent is signed, and every incoming one without a valid signature, or
with a timestamp older than its stream's last, is dropped and counted; so is
every MAVLink 1 frame, which cannot be signed.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from executive.schema.clock import wall

KEY_BYTES = 32
# MAVLink signing timestamps count 10 µs units from 2015-01-01 00:00:00 UTC.
EPOCH_2015 = 1420070400


class SigningKeyError(ValueError):
    """The key file is missing, unreadable or unusable; the message names the file and the expected form."""


def read_key(path: str | Path) -> bytes:
    """A 32-byte key file, or a passphrase (one line of text) hashed with SHA-256 as MAVProxy's
    ``signing setup PASSPHRASE`` does."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise SigningKeyError(f"{p}: cannot read the signing key: {exc.strerror or exc}") from exc
    if len(data) == KEY_BYTES:
        return data
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise SigningKeyError(f"{p}:1: expected a {KEY_BYTES}-byte key or a passphrase on one line of text "
                        f"({len(data)} bytes that are not text)") from None
    lines = text.splitlines()
    passphrase = lines[0].strip() if lines else ""
    if not passphrase or len([line for line in lines if line.strip()]) != 1:
        raise SigningKeyError(f"{p}:1: expected a {KEY_BYTES}-byte key or a passphrase on one line of text")
    return hashlib.sha256(passphrase.encode("utf-8")).digest()


@dataclass(frozen=True)
class KeyFile:
    path: str
    key: bytes = field(repr=False)

    @classmethod
    def read(cls, path: str) -> KeyFile:
        return cls(path, read_key(path))


def timestamp_now() -> int:
    """The signing timestamp for now (MAVLink: 10 µs units since 2015-01-01)."""
    return int((max(wall(), EPOCH_2015) - EPOCH_2015) * 100_000)


def disable(mav: Any) -> None:
    mav.signing.secret_key = None
    mav.signing.sign_outgoing = False
    mav.signing.allow_unsigned_callback = None


def setup_signing(mav: Any, target_system: int, target_component: int, key: bytes) -> Any:
    """SETUP_SIGNING: give the autopilot ``key`` (ArduPilot keeps it in its storage; all zeros removes it).
    The protocol has no answer: the autopilot signing with it is the answer."""
    return mav.setup_signing_encode(target_system, target_component, list(key), timestamp_now())


def _refuse_unsigned(mav: Any, msg_id: int) -> bool:
    return False


def enable(mav: Any, key: bytes, link_id: int = 0) -> None:
    """Sign everything ``mav`` (pymavlink's ``MAVLink``) sends; accept only what verifies with ``key``."""
    mav.signing.secret_key = key
    mav.signing.sign_outgoing = True
    # With a callback, pymavlink counts what it refuses (reject_count); it refuses what the callback does.
    mav.signing.allow_unsigned_callback = _refuse_unsigned
    mav.signing.link_id = link_id
    mav.signing.timestamp = timestamp_now()


@dataclass(frozen=True)
class SigningCounts:
    verified: int
    bad_signature: int  # signed, but not with our key, or replayed
    unsigned: int  # no signature (MAVLink 1 frames included)

    @classmethod
    def of(cls, mav: Any) -> SigningCounts:
        s = mav.signing
        return cls(s.goodsig_count, s.badsig_count, max(0, s.reject_count - s.badsig_count))

    @property
    def dropped(self) -> int:
        return self.bad_signature + self.unsigned

    def as_dict(self) -> dict[str, int]:
        return {"verified": self.verified, "bad_signature": self.bad_signature, "unsigned": self.unsigned}

    def __str__(self) -> str:
        return (f"{self.verified} verified, {self.bad_signature} with a wrong signature and "
                f"{self.unsigned} unsigned dropped")

    def why_no_link(self) -> str | None:
        """What signing says about an autopilot that was never found, or None when it says nothing."""
        if self.bad_signature:
            return (f"signing failed: {self.bad_signature} messages had a signature that does not verify with "
                    f"this key (a different key on the autopilot?)")
        if self.unsigned and not self.verified:
            return (f"signing failed: {self.unsigned} unsigned messages were dropped (the autopilot does not "
                    f"sign: give it the key with `bt-exec setup-signing`)")
        return None
