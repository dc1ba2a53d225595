"""What a flight campaign and a fleet campaign share on the command line (executive.cli.campaign_setup): the
folder taken or refused before anything flies, and the flights already flown kept when it resumes."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from executive.cli.campaign_setup import settled, to_fly


@dataclass(frozen=True)
class Spec:
    number: int
    homes: tuple[tuple[float, float], ...] = ((-30.07, -51.12),)

    def as_json(self) -> dict:
        return {"number": self.number, "homes": self.homes}  # tuples: JSON reads them back as lists


def test_flown_of_the_same_spec_are_kept_the_rest_left_to_fly_and_resuming_said(tmp_path: Path, capsys) -> None:
    specs = [Spec(1), Spec(2), Spec(3)]
    folders = [tmp_path / f"{s.number:06d}" for s in specs]
    records = {folders[0]: {"mission": json.loads(json.dumps(Spec(1).as_json()))},
               folders[1]: {"mission": {"number": 2, "homes": [[0.0, 0.0]]}}}  # flown with other homes
    kept, todo = to_fly(specs, folders, records.get, "mission", "missions", tmp_path)
    assert kept == [records[folders[0]]] and todo == [(Spec(2), folders[1]), (Spec(3), folders[2])]
    assert capsys.readouterr().err == f"resuming: 1 of 3 missions already flown in {tmp_path}\n"


def test_a_folder_of_a_campaign_of_other_settings_is_refused_and_a_new_one_written(tmp_path: Path, capsys) -> None:
    folder = tmp_path / "c"
    assert settled(folder, {"seed": 1})
    assert json.loads((folder / "campaign-settings.json").read_text()) == {"seed": 1}
    assert settled(folder, {"seed": 1})  # the same: resumed
    assert not settled(folder, {"seed": 2})
    assert "holds a campaign of other settings (seed 1)" in capsys.readouterr().err
