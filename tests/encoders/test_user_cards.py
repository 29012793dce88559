"""Your own encoder with no edit of the package: a card file, a cards folder, an entry-point plugin."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch

import encoders
from encoders.cards import CARDS_ENV
from h2r_base.errors import ConfigError
from tests.conftest import cli_in_process
from tests.encoders.checkpoint_layouts import LAYOUTS, expand

#: A ViT small enough to encode a smoke run in seconds (patch 16 at 32 px: 4 tokens).
DIMS = {"D": 64, "L": 2, "P": 16, "N": 4, "Dd": 32, "Ld": 1, "H": 16, "T": 24}


def mae_checkpoint(path: Path, seed: int = 0) -> Path:
    """A file in the layout MAE's ``main_pretrain.py`` saves (encoder and decoder under ``model``)."""
    gen = torch.Generator().manual_seed(seed)
    model = {}
    for template in LAYOUTS["mae-pretrain"]["model"]:
        model.update({k: torch.randn(s, generator=gen) * 0.05 for k, s in expand(template, DIMS).items()})
    torch.save({"model": model, "optimizer": {}, "epoch": 799, "scaler": {}, "args": None}, path)
    return path


def card_text(name: str, weights_file: str, **extra: str) -> str:
    lines = {"name": f'"{name}"', "description": '"my MAE"', "architecture": '"timm:vit_base_patch16_224"',
             "format": '"mae"', "weights_file": f'"{weights_file}"', "source": '"my lab"', "input_size": "32", **extra}
    body = "\n".join(f"{k} = {v}" for k, v in lines.items() if v is not None)
    return body + "\n[arch_kwargs]\nimg_size = 32\nembed_dim = 64\ndepth = 2\nnum_heads = 2\n"


def my_card(folder: Path, name: str = "my-mae", **extra: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    mae_checkpoint(folder / f"{name}.pth")
    path = folder / f"{name}.toml"
    path.write_text(card_text(name, f"{name}.pth", **extra))
    return path


def test_a_card_file_builds_with_its_weights_beside_it(tmp_path):
    card = my_card(tmp_path / "elsewhere")
    enc = encoders.make(str(card))
    assert enc.name == "my-mae" and enc.dim == 64
    assert enc.encode(torch.zeros(2, 32, 32, 3, dtype=torch.uint8).numpy()).shape == (2, 64)
    ref = encoders.card_reference(str(card))
    assert ref["name"] == "my-mae" and ref["path"] == str(card.resolve()) and len(ref["sha256"]) == 64
    assert encoders.check_encoder(str(card)) == "my-mae" and "my-mae" not in encoders.names()


def test_a_cards_folder_and_a_plugin_register_names(tmp_path, monkeypatch):
    my_card(tmp_path / "lab")
    monkeypatch.setenv(CARDS_ENV, str(tmp_path / "lab"))
    assert "my-mae" in encoders.names() and encoders.make("my-mae").dim == 64
    # a plugin: an installed distribution whose h2r.encoders entry point gives a folder of cards
    my_card(tmp_path / "plugin" / "lab_cards" / "cards", name="plugin-mae")
    pkg = tmp_path / "plugin" / "lab_cards"
    (pkg / "__init__.py").write_text("from pathlib import Path\nCARDS = Path(__file__).parent / 'cards'\n")
    info = tmp_path / "plugin" / "lab_cards-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: lab-cards\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[h2r.encoders]\nlab = lab_cards:CARDS\n")
    monkeypatch.syspath_prepend(str(tmp_path / "plugin"))
    assert {"my-mae", "plugin-mae"} <= set(encoders.names())
    assert encoders.make("plugin-mae").name == "plugin-mae"
    # the same name from two places is refused, naming both
    my_card(tmp_path / "lab2", name="plugin-mae")
    monkeypatch.setenv(CARDS_ENV, f"{tmp_path / 'lab'}:{tmp_path / 'lab2'}")
    with pytest.raises(ConfigError, match="declared twice"):
        encoders.names()


def test_a_card_file_runs_and_its_path_and_hash_are_in_the_result(tmp_path, capsys):
    card = my_card(tmp_path / "lab")
    results = tmp_path / "results"
    rc, out = cli_in_process(["--encoder", str(card), "--suite", "cortexbench", "--tasks", "ButtonPress",
                              "--preset", "smoke", "--results", str(results), "--no-progress"], capsys)
    assert rc == 0, out.err
    (path,) = (results / "runs").glob("*.json")
    assert path.name.startswith("my-mae-cortexbench-bc-smoke-")
    config = json.loads(path.read_text())["config"]
    assert config["encoder"] == "my-mae"
    assert config["encoder_card"] == encoders.card_reference(str(card))
    assert "| my-mae | bc | smoke |" in out.out
    # an edited card is another configuration: another result file, not a resumed one
    card.write_text(card.read_text().replace('"my MAE"', '"my MAE, edited"'))
    from h2r_eval.pipeline import Run, RunRequest
    from h2r_eval.presets import PRESETS

    request = RunRequest(encoder=str(card), suite="cortexbench", policy="bc", preset=PRESETS["smoke"],
                         tasks=["ButtonPress"], results_dir=results, progress=False)
    assert Run(request).record.path != path


BAD_CARDS = {
    "missing field": ({"source": None}, "missing fields ['source']"),
    "unknown format": ({"format": '"mea"'}, "unknown checkpoint format 'mea' (valid: mae, mvp, r3m"),
    "unknown architecture": ({"architecture": '"timm-vit"'}, "unknown architecture 'timm-vit'"),
    "weights missing": ({"weights_file": '"gone.pth"'}, "weights for 'my-mae' not found at"),
    "weights corrupt": ({"weights_file": '"corrupt.pth"'}, "corrupt.pth"),
}


@pytest.mark.parametrize("case", list(BAD_CARDS))
def test_a_bad_card_is_one_line_exit_2_and_nothing_written(tmp_path, capsys, case):
    fields, message = BAD_CARDS[case]
    card = my_card(tmp_path / "lab")
    card.write_text(card_text("my-mae", "my-mae.pth", **{k: v for k, v in fields.items() if k != "weights_file"})
                    .replace('"my-mae.pth"', fields.get("weights_file", '"my-mae.pth"')))
    (tmp_path / "lab" / "corrupt.pth").write_bytes(b"PK\x03\x04 not a checkpoint")
    results = tmp_path / "results"
    rc, out = cli_in_process(["--encoder", str(card), "--suite", "cortexbench", "--tasks", "ButtonPress",
                              "--preset", "smoke", "--results", str(results), "--no-progress"], capsys)
    err = out.err.strip()
    assert rc == 2 and err.count("\n") == 0 and message in err, err
    assert not results.exists()


def test_a_card_taking_a_registered_name_or_a_missing_file_is_refused(tmp_path, capsys):
    card = my_card(tmp_path / "lab", name="random-vit-tiny")
    with pytest.raises(ConfigError, match="already the name of a built-in encoder"):
        encoders.check_encoder(str(card))
    with pytest.raises(ConfigError, match="card file .*nowhere.toml not found"):
        encoders.check_encoder(str(tmp_path / "nowhere.toml"))
    rc, out = cli_in_process(["encoders", "--cards", str(tmp_path / "no-such-dir")], capsys)
    assert rc == 2 and "no-such-dir: not a folder" in out.err
