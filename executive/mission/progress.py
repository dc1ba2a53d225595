"""What a flight reports of its mission: progress through the plan, and how its upload went. A flight's alone:
checking a mission builds neither."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from executive.mavlink.mission_transfer import TransferResult


@dataclass(frozen=True)
class Progress:
    pois_reached: int
    pois_total: int
    current_seq: int | None  # the highest MISSION_CURRENT seen while the mission flew
    pois_unconfirmed: tuple[int, ...] = ()  # passed, but their MISSION_ITEM_REACHED never arrived
    reached: tuple[int, ...] = ()  # which PoIs were reached (or passed), by their number in flight order (1-based)


def numbers_in_file(reached: Sequence[int], order: Sequence[int] | None, numbers: Sequence[int] | None) -> set[int]:
    """The PoIs ``reached`` (Progress.reached: numbers in flight order, from 1) as numbered in the file: through
    the route's ``order`` (flight order -> the order read), then a resumed flight's ``numbers`` (the order read ->
    the file's); None for either: the same order."""
    return {_in_file(flown, order, numbers) for flown in reached}


def file_numbers(total: int, order: Sequence[int] | None, numbers: Sequence[int] | None = None) -> list[int]:
    """The number in the file of each of ``total`` PoIs in flight order (as numbers_in_file numbers them)."""
    return [_in_file(flown, order, numbers) for flown in range(1, total + 1)]


def _in_file(flown: int, order: Sequence[int] | None, numbers: Sequence[int] | None) -> int:
    read = order[flown - 1] if order is not None and flown <= len(order) else flown - 1
    return int(numbers[read]) if numbers is not None and read < len(numbers) else read + 1


@dataclass(frozen=True)
class UploadReport:
    result: TransferResult | None
    items: int
    seconds: float | None
    verified: bool
    verify_s: float | None
    detail: str = ""
    items_sent: int | None = None  # items the autopilot asked for and was sent (0: refused at MISSION_COUNT)
    refusals: tuple[TransferResult, ...] = ()  # transient refusals answered by a fresh upload before this one

