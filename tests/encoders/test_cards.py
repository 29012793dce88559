"""The zoo: every card parses, every row of the paper's tables maps to exactly one card."""

from __future__ import annotations

import pytest

import encoders
from encoders.cards import load_card, zoo_cards
from h2r_base.errors import ConfigError
from h2r_eval.tables import paper_rows as table_rows
from h2r_eval.tables import paper_tables

PAPER_CARDS = [
    "mae-ssv2", "mae-h2r", "r3m-ssv2", "r3m-h2r", "mae-ego4d", "mae-ego4d-h2r", "r3m-ego4d", "r3m-ego4d-h2r",
    "r3m-droid", "mae-h2r-ur5", "mae-h2r-franka", "r3m-h2r-ur5", "r3m-h2r-franka", "mae-cutmix1", "mae-cutmix2",
    "mae-cutmix3", "r3m-cutmix1", "r3m-cutmix2", "r3m-cutmix3", "mae-h2r-lightaug", "r3m-h2r-lightaug",
    "h2r-no-overlay", "h2r-no-retarget",
]
BASELINES = ["r3m-resnet50", "mvp-vit-b", "vc1-vit-b"]


def paper_rows() -> set[tuple[str, str]]:
    """Every (table, encoder row) of the paper's tables (the packaged copy), whatever the table's nesting."""
    return {(name, row) for name in paper_tables()["tables"] for row in table_rows(name)}


def test_every_paper_row_maps_to_exactly_one_card():
    owners: dict[tuple[str, str], list[str]] = {}
    for card in zoo_cards().values():
        for row in card.paper_rows:
            owners.setdefault(tuple(row), []).append(card.name)
    rows = paper_rows()
    assert len(rows) > 40
    unmapped = sorted(rows - set(owners))
    doubled = {r: c for r, c in owners.items() if len(c) > 1}
    stray = sorted(set(owners) - rows)
    assert not unmapped and not doubled and not stray, (unmapped, doubled, stray)
    assert owners[("simvsreal", "R3M")] == ["r3m-ssv2"]
    assert owners[("il_res", "MAE (H2R)")] == ["mae-h2r"] and owners[("il_res2", "MAE (H2R)")] == ["mae-ego4d-h2r"]


def test_required_cards_exist_and_parse():
    cards = zoo_cards()
    for name in PAPER_CARDS + BASELINES:
        assert name in cards, name
    for name in PAPER_CARDS:
        assert cards[name].architecture == "timm:vit_base_patch16_224", "the paper's encoders are ViT-B"
    for name in BASELINES:
        assert cards[name].source.startswith("https://"), "public baselines name their download source"
    assert cards["r3m-resnet50"].architecture == "torchvision:resnet50"


def test_listing_reports_weights(tmp_path, monkeypatch):
    monkeypatch.setenv("H2R_HOME", str(tmp_path))
    listed = {e.name: e for e in encoders.available()}
    assert not listed["mae-h2r"].weights_available and listed["random-vit-tiny"].weights_available
    (tmp_path / "weights").mkdir()
    (tmp_path / "weights" / "mae-h2r.pth").write_bytes(b"")
    assert {e.name: e for e in encoders.available()}["mae-h2r"].weights_available


def test_bad_card_is_a_clear_error(tmp_path):
    bad = tmp_path / "x.toml"
    bad.write_text('name = "x"\ncolour = "red"\n')
    with pytest.raises(ConfigError, match="unknown fields \\['colour'\\]"):
        load_card(bad)
