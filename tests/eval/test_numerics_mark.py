"""Cells from different CPU classes or numerics settings are marked in the run summary and in tables.

Built from the result files ``make demo`` wrote on an AMD EPYC (``data/make-demo-amd-epyc``) and a copy
of one as if trained on an AVX-512 Xeon: the same cell on two such CPUs is two draws of the training
noise (docs/reproducibility.md), so a paired test between them no longer holds everything but the
encoder fixed.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

from h2r_eval.report import comparison_table
from h2r_eval.results import cpu_id
from h2r_eval.tables.fingerprints import numerics_class, numerics_conflicts, run_numerics

DATA = Path(__file__).parent / "data" / "make-demo-amd-epyc"
XEON = {"cpu_model": "Intel(R) Xeon(R)", "torch_cpu_capability": "AVX512"}


def load_fixture(name):
    return json.loads(next(DATA.glob(f"{name}-*.json")).read_text())


def on_machine(run, **fields):
    """A copy of ``run`` whose cells record ``fields`` in their ``machine`` (trained elsewhere)."""
    run = copy.deepcopy(run)
    for cells in run["results"].values():
        for cell in cells.values():
            cell["machine"].update(fields)
    return run


def _on_xeon(run):
    return on_machine(run, **XEON)


def test_the_fixture_records_its_numerics_class():
    assert run_numerics(load_fixture("random-vit-tiny")) == {"AMD EPYC AVX2, 2 threads"}
    assert numerics_class({**load_fixture("random-vit-tiny")["results"]["h2r/CortexBench-Hammer-v0"]["0"]["machine"],
                           "torch_deterministic_algorithms": False, "cuda": True}) == \
        "AMD EPYC AVX2, 2 threads, nondeterministic, CUDA"


def test_one_cpu_class_is_not_marked():
    assert numerics_conflicts([load_fixture("random-vit-tiny"), load_fixture("sim-mae-tiny")]) == ([], set())
    text = comparison_table([load_fixture("sim-mae-tiny"), load_fixture("random-vit-tiny")])
    assert "‡" not in text and "(p " in text


def test_the_fixture_beside_a_cell_of_another_cpu_class_is_marked():
    amd, xeon = load_fixture("random-vit-tiny"), _on_xeon(load_fixture("sim-mae-tiny"))
    [line], marked = numerics_conflicts([amd, xeon])
    assert marked == {amd["run_id"], xeon["run_id"]}
    assert "AMD EPYC AVX2, 2 threads: " + amd["run_id"] in line and "Intel(R) Xeon(R) AVX512" in line
    text = comparison_table([xeon, amd])
    row = next(r for r in text.splitlines() if r.startswith("| sim-mae-tiny − random-vit-tiny"))
    assert "‡" in row and "(p " in row, "still compared, and marked"
    assert "‡ cells from different CPU classes or numerics" in text and "two draws of the training noise" in text


ZEN5_CPUINFO = """processor\t: 0
vendor_id\t: AuthenticAMD
cpu family\t: 26
model\t\t: 2
model name\t: AMD EPYC
flags\t\t: fpu sse sse2 sse4_2 avx avx2 fma avx512f avx512dq avx512bw

processor\t: 1
"""


def test_the_cpu_id_reads_family_model_and_the_widest_vector_extension():
    assert cpu_id(ZEN5_CPUINFO) == "family 26 model 2 AVX512"
    assert cpu_id(ZEN5_CPUINFO.replace(" avx512f avx512dq avx512bw", "").replace(": 26", ": 25")
                  .replace(": 2\n", ": 1\n")) == "family 25 model 1 AVX2"
    assert cpu_id("model name\t: something\n") == ""


def test_portable_cells_of_two_cpu_generations_under_one_model_name_are_marked():
    """Measured: the Hammer cell in portable numerics, final loss 0.005754608009010553 (17/50) on a Zen 3
    EPYC and 0.0067210034001618625 (22/50) on a Zen 5 EPYC -- both record ``AMD EPYC`` with torch's
    kernels pinned at AVX2, so only the CPU id tells the two classes apart."""
    portable = {"numerics": "portable", "torch_cpu_capability": "AVX2"}
    zen3 = on_machine(load_fixture("random-vit-tiny"), **portable, cpu_id="family 25 model 1 AVX2")
    zen5 = on_machine(load_fixture("sim-mae-tiny"), **portable, cpu_id="family 26 model 2 AVX512")
    [line], marked = numerics_conflicts([zen3, zen5])
    assert marked == {zen3["run_id"], zen5["run_id"]}
    assert "AMD EPYC (family 25 model 1 AVX2) AVX2, 2 threads, portable numerics" in line
    assert "AMD EPYC (family 26 model 2 AVX512) AVX2, 2 threads, portable numerics" in line
    same = on_machine(load_fixture("sim-mae-tiny"), **portable, cpu_id="family 25 model 1 AVX2")
    assert numerics_conflicts([zen3, same]) == ([], set())
