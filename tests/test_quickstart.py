"""The README's quickstart, run as a new user would: its shell block, copied from the README, in a fresh
folder with a checkpoint in MAE's ``main_pretrain.py`` format beside it.

The one change: the README's card is a ViT-B/16 at 224 px (a real MAE checkpoint); the file this test
makes is a two-block ViT at 32 px, so the card it writes gains that ``input_size`` and ``arch_kwargs``.
Every command line runs as written.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

from tests.encoders.test_user_cards import mae_checkpoint

ROOT = Path(__file__).resolve().parents[1]
SMALL_VIT = 'input_size = 32\n[arch_kwargs]\nimg_size = 32\nembed_dim = 64\ndepth = 2\nnum_heads = 2\n'


def quickstart_block() -> str:
    text = (ROOT / "README.md").read_text()
    block = re.search(r"<!-- quickstart.*?-->\s*```sh\n(.*?)```\s*<!-- /quickstart -->", text, re.DOTALL)
    assert block, "the README has no quickstart block between <!-- quickstart --> markers"
    return block.group(1)


def test_the_readme_quickstart_runs_as_written(tmp_path):
    script = quickstart_block()
    commands = [line for line in script.splitlines() if line.startswith("h2r-eval ")]
    assert commands == ["h2r-eval run --encoder my-mae.toml --suite cortexbench --preset smoke", "h2r-eval report"]
    weights = re.search(r'weights_file = "(.+?)"', script).group(1)
    mae_checkpoint(tmp_path / weights)
    script = script.replace('source = "my lab"\nEOF', f'source = "my lab"\n{SMALL_VIT}EOF')
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    out = subprocess.run(["bash", "-euo", "pipefail", "-c", script], cwd=tmp_path, env=env, capture_output=True,
                         text=True, timeout=900)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    (run,) = (tmp_path / "results" / "runs").glob("my-mae-cortexbench-bc-smoke-*.json")
    assert "| my-mae | bc | smoke |" in out.stdout
    board = (tmp_path / "results" / "LEADERBOARD.md").read_text()
    assert "my-mae" in board and (tmp_path / "results" / "leaderboard.html").is_file()
    assert str((tmp_path / "my-mae.toml").resolve()) in run.read_text()
