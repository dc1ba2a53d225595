"""README is the user's first screen: the two set-up commands first, the aircraft's install, the exit codes, and a
link to every page of the reference (docs/, held to the code by tests/test_docs.py)."""

import re

from executive.tree.outcome import EXIT_ABORTED, EXIT_BAD_INPUT, EXIT_COMPLETED, EXIT_MISSION_REPLACED, EXIT_NO_LINK
from tests.conftest import ROOT
from tests.test_docs import nav_pages

README = (ROOT / "README.md").read_text()


def test_opens_with_the_two_commands():
    blocks = re.findall(r"```sh\n(.*?)\n```", README, re.S)
    assert "bt-exec missions/survey.yaml --sim" in blocks[0] and "pip install -e ." in blocks[0]
    assert "pip install -e '.[test]'" in blocks[1] and "pytest" in blocks[1]


def test_ci_finds_the_test_command_and_it_installs_mkdocs():
    """.ci/run runs README's line matching `apt-get .*\\.\\[test\\]`, then builds the docs with the mkdocs it
    installed: the test extra must bring it."""
    import tomllib
    line = next(x for x in README.splitlines() if re.search(r"apt-get .*\.\[test\]", x))
    assert "python -m pytest" in line
    extra = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]["test"]
    assert any(re.match(r"mkdocs\b", dep) for dep in extra), extra
    assert "mkdocs build --strict" in (ROOT / ".ci" / "run").read_text()


def test_the_set_up_commands_work_with_sudo_and_as_root_without_it():
    commands = [line for line in README.splitlines() if "apt-get install" in line and ".venv/bin/" in line][:2]
    assert len(commands) == 2
    for command in commands:
        assert "sudo apt-get" not in command.replace("$(command -v sudo) apt-get", "")


def test_the_exit_codes_and_the_systemd_unit_agree_with_the_code():
    table = dict(re.findall(r"^\| ([0-4]) \| (.*) \|$", README, re.M))
    assert table[str(EXIT_COMPLETED)].startswith("the mission completed")
    assert table[str(EXIT_ABORTED)].startswith("aborted")
    assert table[str(EXIT_BAD_INPUT)].startswith("bad input")
    assert table[str(EXIT_NO_LINK)].startswith("no link")
    assert table[str(EXIT_MISSION_REPLACED)].startswith("mission replaced")
    # exit 3 (no autopilot yet) is restarted; completed, aborted, bad input and a mission replaced are not.
    assert f"RestartPreventExitStatus={EXIT_COMPLETED} {EXIT_ABORTED} {EXIT_BAD_INPUT} {EXIT_MISSION_REPLACED}\n" \
        in README


def test_links_every_page_of_the_docs_and_stays_a_front_page():
    for page in nav_pages():
        assert f"](docs/{page})" in README, f"README does not link docs/{page}"
    for target in re.findall(r"\]\(((?:docs/)?[^)#:]+)(?:#[^)]*)?\)", README):
        assert (ROOT / target).exists(), f"README links {target}, which does not exist"
    assert len(README.splitlines()) <= 250, "README is the front page: the reference goes in docs/"
