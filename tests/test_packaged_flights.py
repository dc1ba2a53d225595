"""The missions and trees README flies ship in the package (executive/flights): named on the command line where no
such file is, the packaged copy is loaded; and an installed wheel, far from any checkout, checks the flagship."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from behaviours import leaf_registry
from executive.flight.mission_file import Mission, load_any, load_mission
from executive.tree.loader.packaged import FLIGHTS, packaged, packaged_names
from tests.conftest import ROOT


def test_the_package_holds_every_mission_and_tree_of_the_top_level_folders():
    for folder in ("missions", "trees"):
        here = sorted(p.name for p in (ROOT / folder).iterdir())
        assert sorted(p.name for p in (FLIGHTS / folder).iterdir()) == here and here
    assert {"survey", "grid", "inspect"} <= set(packaged_names())


def test_a_name_that_is_no_file_here_is_the_packaged_one(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    survey = (ROOT / "missions" / "survey.yaml").resolve()
    for given in ("survey", "survey.yaml", "missions/survey.yaml"):
        assert packaged(given) == survey, given
    assert packaged("trees/emergency.yaml") == (ROOT / "trees" / "emergency.yaml").resolve()
    for given in ("nowhere", "missions/nowhere.yaml", "other/survey.yaml", "survey.poi", "emergency",
                  str(tmp_path / "survey.yaml")):
        assert packaged(given) is None, given
    mission = load_mission("missions/survey.yaml", leaf_registry())
    assert mission.path == survey and mission.name == "Campus do Vale survey"
    assert not isinstance(load_any("trees/survey.yaml", leaf_registry()), Mission)


def test_a_file_here_wins_over_the_packaged_one(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "missions").mkdir()
    mine = tmp_path / "missions" / "survey.yaml"
    shutil.copy(ROOT / "missions" / "survey.yaml", mine)
    shutil.copy(ROOT / "missions" / "path.poi", tmp_path / "missions")
    shutil.copytree(ROOT / "trees", tmp_path / "trees")
    assert packaged("missions/survey.yaml") is None
    assert load_mission("missions/survey.yaml", leaf_registry()).path == Path("missions/survey.yaml")


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_an_installed_wheel_checks_the_packaged_survey_from_anywhere(tmp_path):
    """Build the wheel (not editable), install it without its dependencies into a fresh venv (they come from this
    venv's site-packages, on PYTHONPATH: no index needed), and check the flagship mission from a folder with no
    checkout in it."""
    source = tmp_path / "source"  # what the wheel is built from, so that setuptools' build/ is not left here
    source.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, source / name)
    for folder in ("executive", "behaviours", "missions", "trees"):
        shutil.copytree(ROOT / folder, source / folder, symlinks=True,
                        ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    wheels = tmp_path / "wheels"
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                            "-w", str(wheels), str(source)], capture_output=True, text=True, timeout=240)
    if build.returncode != 0 and "No module named" in build.stderr and "wheel" in build.stderr:
        pytest.skip("the wheel package is not installed (pip install wheel)")
    assert build.returncode == 0, build.stderr
    (wheel,) = wheels.glob("bt_exec-*.whl")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    python = str(venv / "bin" / "python")
    # The dependencies (and pip) from this venv's site-packages, less this checkout's own editable installs (bt-exec
    # and the example plugin, whose entry point would name a module that is not there).
    deps = tmp_path / "deps"
    deps.mkdir()
    for entry in Path(sysconfig.get_path("purelib")).iterdir():
        if not entry.name.startswith(("bt_exec", "__editable__")) and entry.suffix != ".pth":
            (deps / entry.name).symlink_to(entry)
    env = {**os.environ, "PYTHONPATH": str(deps)}
    done = subprocess.run([python, "-m", "pip", "install", "--no-deps", "--no-index", "-q", str(wheel)],
                          capture_output=True, text=True, timeout=120, env=env)
    assert done.returncode == 0, done.stderr
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    where = subprocess.run([python, "-c", "import executive; print(executive.__file__)"], capture_output=True,
                           text=True, cwd=elsewhere, env=env, timeout=60)
    assert where.stdout.startswith(str(venv)), (where.stdout, where.stderr)  # the wheel's copy, not the checkout
    for given in ("missions/survey.yaml", "survey"):
        out = subprocess.run([str(venv / "bin" / "bt-exec"), "check", given], capture_output=True, text=True,
                             cwd=elsewhere, env=env, timeout=120)
        assert out.returncode == 0, out.stderr
        assert f"{given}: ok (mission)" in out.stdout
