"""The table seam: specs are discovered from files, checked against the packaged paper tables."""

from __future__ import annotations

import pytest

from h2r_base.errors import ConfigError, UnknownNameError
from h2r_eval.policies import policy_names
from h2r_eval.presets import PRESETS
from h2r_eval.tables import SPECS_DIR, get_table_spec, load_table_spec, paper_rows, paper_tables, table_specs


def test_the_paper_tables_ship_with_the_package():
    tables = paper_tables()["tables"]
    assert len(tables) == 12 and tables["il_res"]["rows"]["MAE (H2R)"]["Lift"] == 95.5
    assert paper_rows("il_res") == ["MAE (SSv2)", "MAE (H2R)", "R3M (SSv2)", "R3M (H2R)"]
    assert "MAE+H2R" in paper_rows("sub_goal") and "MAE (H2R-UR5)" in paper_rows("cross_embodiment")


def test_specs_are_discovered_one_file_per_table():
    specs = table_specs()
    assert set(specs) == {p.stem for p in SPECS_DIR.glob("*.toml")} >= {"il_res", "simvsreal"}
    il_res = get_table_spec("il_res")
    assert [g.name for g in il_res.groups] == ["Robomimic", "PushT", "RLBench", "CortexBench"]
    assert il_res.env_ids()[:3] == ["h2r/Robomimic-MoveCan-v0", "h2r/Robomimic-Square-v0", "h2r/Robomimic-Lift-v0"]
    assert il_res.caption.startswith("Simulation benchmark")


@pytest.mark.parametrize("table", sorted(table_specs()))
def test_every_spec_names_a_preset_and_registered_policies(table):
    spec = get_table_spec(table)
    assert spec.preset in PRESETS
    groups = spec.groups or [None]
    policies = {spec.options(block, g, row).get("policy") for block in (list(spec.blocks) or [None]) for g in groups
                for row in paper_rows(table)}
    assert spec.unsupported or policies <= set(policy_names()), policies
    assert all(env_id.startswith("h2r/") for env_id in spec.env_ids())


def test_bad_specs_are_clear_errors(tmp_path):
    bad = tmp_path / "x.toml"
    bad.write_text('table = "il_rez"\ngroups = []\n')
    with pytest.raises(UnknownNameError, match="did you mean 'il_res'"):
        load_table_spec(bad)
    bad.write_text('table = "simvsreal"\n[[groups]]\nname = "Robomimic"\npolicy = "bc"\ntasks = { Lift = "h2r/Robomimic-Lift-v0" }\n')
    with pytest.raises(ConfigError, match="differ from the paper's"):
        load_table_spec(bad)
    with pytest.raises(UnknownNameError, match="unknown table"):
        get_table_spec("nope")
