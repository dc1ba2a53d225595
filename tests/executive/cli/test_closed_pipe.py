"""Every command ends quietly on a closed pipe (issue 31: `bt-exec replay LOG | head -1` was a BrokenPipeError
traceback): no traceback, no "Exception ignored", exit 141 as a shell says of a command ended by SIGPIPE."""

import os
import subprocess
import sys

import pytest

from tests.conftest import ROOT


@pytest.mark.parametrize("argv", [["replay", "{log}"], ["leaves"], ["show", str(ROOT / "missions" / "survey.yaml")],
                                  ["--help"], ["sim", "--help"]])
def test_a_command_writing_to_a_closed_pipe_ends_quietly(argv, tmp_path):
    log = tmp_path / "f.jsonl"
    log.write_text('{"t": 0.0, "tick": 0, "header": {"mission": "m", "pois_source": "p.csv"}}\n')
    read, write = os.pipe()
    os.close(read)  # the reader is gone before the first byte, as `| head -1` is after its line
    try:
        done = subprocess.run([sys.executable, "-m", "executive.cli", *(a.format(log=log) for a in argv)],
                              stdout=write, stderr=subprocess.PIPE, cwd=ROOT, timeout=50)
    finally:
        os.close(write)
    err = done.stderr.decode()
    assert "Traceback" not in err and "Exception ignored" not in err and "BrokenPipe" not in err, err
    assert done.returncode == (0 if "--help" in argv else 141), err  # argparse's help ignores a closed pipe
