"""``h2r-eval``: the command line of the harness.

    h2r-eval --encoder E[,E2,...] --suite S --policy P [--tasks T ...] [--seeds 0,1,2] [--preset quick]
             [--mode frozen|finetune] [--inputs pooled|tokens] [--temporal-ensemble C]
             [--option KEY=VALUE ...] [--save-policies DIR] [--demos expert|expert+dagger:R|FORMAT:PATH]
    h2r-eval demos record --suite S [--tasks T ...] [--n N] [--preset P]
    h2r-eval demos export --suite S --tasks T [--n N] --to DIR
    h2r-eval demos import FORMAT FILE --env ID [--cameras C] [--image-size 84]
    h2r-eval table ID [--preset P] [--rows R,...] [--policy P] [--stand-in [ROW=]E] [--format text|markdown|latex|csv|json]
                      [--select final|max] [--allow-mismatch] [--no-run]
    h2r-eval table --list
    h2r-eval validate --suite S [--policy P] [--preset quick] [--encoders E,...] [--ladder] [--out FILE]
    h2r-eval probe --encoder E[,E2,...] --suite S [--preset quick] [--encode]
    h2r-eval power [--delta D] [--episodes N] [--discordance d] [--alpha 0.05] [--power 0.8]
    h2r-eval report [--allow-mismatch]
    h2r-eval submit RESULT.json
    h2r-eval envs [--suite S] [--tag T] [--episodes 20] [--record] | --markdown
    h2r-eval encoders
    h2r-eval policies
    h2r-eval pretrain [--method mae|r3m] [--preset P] [--data DIR] ...
    h2r-eval pretrain --preset distilled-vit-tiny --suite S [--fraction F] [--demo-density dense]

Bad input (an unknown name, a bad value) prints one line naming the valid choices and exits 2.
This package is the top of the stack: nothing else in the project imports it.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import threading
import time
from pathlib import Path


def _cap_threads() -> int:
    n = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ.setdefault(var, str(n))
    return n


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit 2, no usage dump)."""

    def error(self, message: str):
        self.exit(2, f"h2r-eval: error: {message} (see h2r-eval --help)\n")


def _csv_list(text: str) -> list[str]:
    return [t for t in text.split(",") if t]


def _seeds(text: str) -> list[int]:
    try:
        seeds = [int(t) for t in _csv_list(text)]
    except ValueError:
        seeds = []
    if not seeds:
        raise argparse.ArgumentTypeError(f"seeds must be comma-separated integers, got '{text}'")
    twice = sorted({s for s in seeds if seeds.count(s) > 1})
    if twice:
        raise argparse.ArgumentTypeError(f"training seed {twice[0]} is given twice in '{text}'")
    return seeds


def _workers(text: str) -> int | str:
    """``auto`` (resolved once torch's threads are capped: see :func:`h2r_eval.cli.commands.workers`) or N."""
    return "auto" if text.strip().lower() == "auto" else _positive(text)


def _positive(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        v = -1
    if v <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got '{text}'")
    return v


def _fraction(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        v = float("nan")
    if not 0.0 < v <= 1.0:
        raise argparse.ArgumentTypeError(f"must be a number in (0, 1], got '{text}' (0 is random-vit-tiny itself)")
    return v


def _option(text: str) -> tuple[str, object]:
    """``KEY=VALUE``; the value is read as JSON when it parses (numbers, true/false, null, lists)."""
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"options are KEY=VALUE, got '{text}'")
    try:
        return key, json.loads(value)
    except json.JSONDecodeError:
        return key, value


def _add_cards(p: argparse.ArgumentParser) -> None:
    p.add_argument("--cards", type=Path, action="append", default=[], metavar="DIR",
                   help="also read the encoder cards in this folder (repeatable; sets $H2R_CARDS for the workers)")


def _add_compute(p: argparse.ArgumentParser) -> None:
    p.add_argument("--device", choices=("auto", "cpu", "cuda"), default=None,
                   help="where the encoders, policies and pre-training run: auto (default: CUDA when torch sees "
                        "it) | cpu | cuda; recorded per cell; sets $H2R_DEVICE")
    p.add_argument("--numerics", choices=("native", "portable"), default=None,
                   help="CPU kernels: native (default: the fastest for this CPU) | portable (the code paths Intel "
                        "and AMD AVX2 CPUs run alike; slower; see docs/reproducibility.md); sets $H2R_NUMERICS")


def _use_device(device: str | None) -> None:
    """Check ``--device`` now (one line if CUDA is asked for and absent) and hand it to every process."""
    from h2r_base.devices import ENV_VAR, resolve_device

    if device is not None:
        resolve_device(device)
        os.environ[ENV_VAR] = device


def _use_cards(folders: list[Path]) -> None:
    """Put ``--cards`` folders in front of ``$H2R_CARDS`` (env workers and Ray inherit it)."""
    from encoders.cards import CARDS_ENV
    from h2r_base.errors import ConfigError

    for folder in folders:
        if not folder.is_dir():
            raise ConfigError(f"--cards {folder}: not a folder")
    old = [p for p in os.environ.get(CARDS_ENV, "").split(os.pathsep) if p]
    os.environ[CARDS_ENV] = os.pathsep.join([str(f.resolve()) for f in folders] + old)


def _add_common(p: argparse.ArgumentParser, *, suite_required: bool) -> None:
    from h2r_eval.presets import PINNABLE, PRESETS  # no torch: the numerics mode is still unset here

    p.add_argument("--suite", required=suite_required, help="suite name, e.g. cortexbench (see h2r-eval envs)")
    p.add_argument("--tasks", nargs="+", help="task names (Assembly) or ids; default: the whole suite")
    p.add_argument("--preset", default="quick", help=f"{' | '.join(PRESETS)} (default: quick; docs/presets.md)")
    p.add_argument("--preset-option", type=_option, action="append", default=[], metavar="KEY=VALUE",
                   help=f"set one preset field for every task, over the task's own: {', '.join(PINNABLE)} "
                        "(the run is named e.g. quick+n_demos=100)")
    p.add_argument("--cameras", type=_csv_list, help="comma-separated cameras (default: each task's own)")
    p.add_argument("--no-progress", action="store_true", help="hide progress bars")


def _add_run(sub) -> None:
    run = sub.add_parser("run", help="demos -> features -> policy -> evaluation -> results (the default)")
    run.add_argument("--encoder", required=True, type=_csv_list,
                     help="encoder name(s) or card file(s) (my.toml), comma-separated")
    run.add_argument("--policy", default="bc", help="policy name (default: bc; see h2r-eval policies)")
    run.add_argument("--seeds", type=_seeds, help="training seeds, e.g. 0,1,2 (default: the preset's)")
    run.add_argument("--checkpoint", help="weights file for the encoder")
    run.add_argument("--lighting", default="default", help="evaluation lighting: default | disturbed | randomized")
    run.add_argument("--demo-lighting", default="default",
                     help="lighting of the recorded demos (randomized: training-time light augmentation)")
    run.add_argument("--env-option", type=_option, action="append", default=[], metavar="KEY=VALUE",
                     help="an env constructor option for demos and evaluation, e.g. --env-option action_mode=delta")
    run.add_argument("--demo-density", metavar="NAME",
                     help="RLBench: train on sparse keyframe demos and act in keyframes (sparse, the default) or on "
                          "every control step (dense); the same as --env-option action_mode=keyframe|delta")
    run.add_argument("--eval-every", type=_positive, metavar="EPOCHS",
                     help="also evaluate every EPOCHS epochs (for max-over-training; the final checkpoint is the default)")
    run.add_argument("--demos", default="expert", metavar="SOURCE",
                     help="training demos: expert (default: recorded by each task's expert); expert+dagger:R, those "
                          "and R DAgger rounds (the policy rolled out on the training seeds, the expert labelling "
                          "what it visits; dual-arm suites); or FORMAT:PATH, a file imported into the demo store, "
                          "e.g. robomimic:lift/ph/low_dim.hdf5 (one task; the first n_demos of the preset)")
    run.add_argument("--no-end-on-success", action="store_true", help="run episodes to the step limit")
    run.add_argument("--until-decided", action="store_true",
                     help="two encoders: evaluate both in looks of 5 more episodes per cell and stop at the first look "
                          "where an anytime-valid test (mixture SPRT on the discordant pairs, alpha 0.01) decides the "
                          "pooled difference, or shows that the preset's episodes could not; a run of its own")
    run.add_argument("--results", type=Path, default=Path("results"), help="results directory (default: results)")
    run.add_argument("--mode", help="policy option 'mode': frozen (cached encoder outputs) | finetune (dp, act)")
    run.add_argument("--inputs", help="policy option 'inputs': pooled | tokens (act: spatial tokens)")
    run.add_argument("--temporal-ensemble", type=float, metavar="COEFF",
                     help="policy option 'temporal_ensemble' (act; ACT used 0.01); default: whole chunks")
    run.add_argument("--option", type=_option, action="append", default=[], metavar="KEY=VALUE",
                     help="any policy setting by name, e.g. --option epochs=50 (see h2r-eval policies)")
    run.add_argument("--save-policies", type=Path, metavar="DIR",
                     help="save each trained policy under DIR/<run id>/<task>-seed<k> (weights + h2r_policy.json)")
    run.add_argument("--workers", type=_workers, default="auto", metavar="N|auto",
                     help="processes the expert demos are recorded and the evaluation envs run in (default auto: "
                          "one per CPU thread torch may use, $H2R_WORKERS when set; 1: this process); the demos "
                          "and episodes do not depend on it")
    _add_executor(run)
    _add_common(run, suite_required=True)
    _add_cards(run)
    _add_compute(run)


def _add_executor(p: argparse.ArgumentParser) -> None:
    p.add_argument("--executor", default="local",
                   help="local (default: this process) | ray (each cell a Ray task; see --address)")
    p.add_argument("--address", help="ray: 'auto' (the cluster `ray start` made here) or HOST:PORT; "
                                     "default: a local cluster for this run")
    p.add_argument("--cpus-per-cell", type=_positive, metavar="N",
                   help="ray: CPUs each cell declares and its torch threads (default: this process's torch threads)")
    p.add_argument("--gpus-per-cell", type=float, metavar="G",
                   help="ray: GPUs each cell declares (default: 1 when the cluster has a GPU, else 0)")


def _add_demos(sub) -> None:
    demos = sub.add_parser("demos", help="the demo store")
    dsub = demos.add_subparsers(dest="demos_command", required=True, parser_class=_Parser)
    rec = dsub.add_parser("record", help="record expert demos into the demo store")
    rec.add_argument("--n", type=_positive, help="demos per task (default: the preset's)")
    rec.add_argument("--workers", type=_workers, default="auto", metavar="N|auto",
                     help="processes recording at once (default auto: one per CPU thread torch may use, "
                          "$H2R_WORKERS when set; 1: this process); the demos do not depend on it")
    _add_common(rec, suite_required=True)
    exp = dsub.add_parser("export", help="export recorded demos to a LeRobotDataset")
    exp.add_argument("--n", type=_positive, help="demos per task (default: the preset's)")
    exp.add_argument("--to", type=Path, required=True, help="target directory (one subfolder per task)")
    _add_common(exp, suite_required=True)
    imp = dsub.add_parser("import", help="import demos recorded elsewhere (robomimic HDF5) into the demo store")
    imp.add_argument("format", help="file format, e.g. robomimic")
    imp.add_argument("path", type=Path, help="the file to import")
    imp.add_argument("--env", required=True, help="target env id, e.g. h2r/Robomimic-Lift-v0")
    imp.add_argument("--cameras", type=_csv_list, help="cameras to re-render (default: the task's)")
    imp.add_argument("--image-size", type=_positive, default=84, help="re-rendered frame side (default 84)")
    imp.add_argument("--no-progress", action="store_true")


def _add_pretrain(sub) -> None:
    pre = sub.add_parser("pretrain", help="MAE / R3M pre-training (or build the default sim-mae-tiny)")
    _add_compute(pre)
    pre.add_argument("--method", default="mae", help="mae | r3m (default: mae)")
    pre.add_argument("--preset", default="smoke",
                     help="paper | smoke | sim-mae-tiny | distilled-vit-tiny (default: smoke)")
    pre.add_argument("--data", help="frame folders / video files folder, or an h2r demo store")
    pre.add_argument("--labels", help="labels file: SSv2's label JSON or {video_id: text}")
    pre.add_argument("--arch", dest="architecture", help="encoder architecture, e.g. timm:vit_base_patch16_224")
    pre.add_argument("--out", help="output folder (default: $H2R_HOME/pretrain/<method>-<preset>)")
    pre.add_argument("--steps", type=_positive, help="optimiser steps (overrides the preset)")
    pre.add_argument("--batch-size", type=_positive, help="batch size (overrides the preset)")
    pre.add_argument("--lr", type=float, help="peak learning rate (overrides the preset)")
    pre.add_argument("--image-size", type=_positive, help="training frame size (overrides the preset)")
    pre.add_argument("--text-encoder", help="R3M: local Hugging Face model folder (default: hashed bag of words)")
    pre.add_argument("--suite", help="distilled-vit-tiny: the suite whose demo frames and task state it learns")
    pre.add_argument("--fraction", type=_fraction, metavar="F",
                     help="distilled-vit-tiny: the share of its training budget, in (0, 1] (default 1; the ladder "
                          "uses 0.1, 0.3, 1)")
    pre.add_argument("--env-option", type=_option, action="append", default=[], metavar="KEY=VALUE",
                     help="distilled-vit-tiny: an env option of the demos it learns from, e.g. action_mode=delta")
    pre.add_argument("--demo-density", metavar="NAME",
                     help="distilled-vit-tiny: a demo density the suite declares (rlbench: sparse, dense)")
    pre.add_argument("--workers", type=_workers, default="auto", metavar="N|auto",
                     help="distilled-vit-tiny: processes recording its demos (default auto)")
    pre.add_argument("--no-progress", action="store_true")


def _stand_in(text: str) -> tuple[str | None, str]:
    """``ENCODER`` (every row without weights) or ``ROW=ENCODER``."""
    row, sep, encoder = text.rpartition("=")
    return (row if sep else None), encoder


def _add_table(sub) -> None:
    tab = sub.add_parser("table", help="run the missing cells of a paper table and print it beside the paper")
    tab.add_argument("table", nargs="?", help="the paper's table id, e.g. il_res (see --list)")
    tab.add_argument("--list", action="store_true", help="list every table: envs, encoders, what is present")
    tab.add_argument("--preset", help="protocol of the cells (default: the spec's, paper)")
    tab.add_argument("--rows", type=_csv_list, help="only these rows, comma-separated (the paper's labels)")
    tab.add_argument("--policy", help="only the cells trained with this policy")
    tab.add_argument("--groups", type=_csv_list, help="only these column groups, e.g. CortexBench,PushT")
    tab.add_argument("--stand-in", type=_stand_in, action="append", default=[], metavar="[ROW=]ENCODER",
                     help="run this encoder where a row's weights are missing (labelled stand-in everywhere)")
    tab.add_argument("--format", default="text", help="text | markdown | latex | csv | json (default: text)")
    tab.add_argument("--out", type=Path, help="also write the output to this file")
    tab.add_argument("--select", default="final", help="final (default) | max: max over training, labelled")
    tab.add_argument("--eval-every", type=_positive, default=10, help="--select max: evaluate every N epochs")
    tab.add_argument("--allow-mismatch", action="store_true", help="show runs with different fingerprints, marked")
    tab.add_argument("--no-run", action="store_true", help="only show what results/ holds")
    _add_executor(tab)
    _add_cards(tab)
    _add_compute(tab)
    tab.add_argument("--results", type=Path, default=Path("results"), help="results directory (default: results)")
    tab.add_argument("--no-progress", action="store_true")


def _add_validate(sub) -> None:
    val = sub.add_parser("validate", help="can this suite and preset tell encoders apart? oracle vs random vs default")
    val.add_argument("--policy", default="bc", help="policy name (default: bc)")
    val.add_argument("--encoders", type=_csv_list, default=None, metavar="E,E2,...",
                     help="the protocol's encoders (default: oracle-state,random-vit-tiny,sim-mae-tiny)")
    val.add_argument("--option", type=_option, action="append", default=[], metavar="KEY=VALUE",
                     help="a policy setting for every encoder's run, e.g. --option epochs=50")
    val.add_argument("--demo-density", metavar="NAME", help="a demo density the suite declares (rlbench: sparse, dense)")
    val.add_argument("--results", type=Path, default=Path("results"), help="results directory (default: results)")
    val.add_argument("--out", type=Path, help="also write the Markdown report to this file")
    val.add_argument("--workers", type=_workers, default="auto", metavar="N|auto",
                     help="env worker processes, as for run (default auto); the episodes do not depend on it")
    val.add_argument("--ladder", action="store_true",
                     help="the positive-control ladder instead: random-vit-tiny < distilled-vit-tiny at 0.1 / 0.3 / 1 "
                          "< oracle-state (built if missing), each rung's success, adjacent paired p, Kendall's tau, "
                          "the probe's R² and its Spearman rho against success; --encoders then names encoders run "
                          "beside the ladder (default: sim-mae-tiny when its weights are here)")
    _add_common(val, suite_required=True)
    _add_cards(val)
    _add_compute(val)


def _add_probe(sub) -> None:
    pro = sub.add_parser("probe", help="rollout-free: ridge probe from cached demo features to the task state, R²")
    pro.add_argument("--encoder", required=True, type=_csv_list,
                     help="encoder name(s) or card file(s) (my.toml), comma-separated")
    pro.add_argument("--env-option", type=_option, action="append", default=[], metavar="KEY=VALUE",
                     help="an env option of the demos, as the run used (e.g. action_mode=delta)")
    pro.add_argument("--demo-density", metavar="NAME", help="a demo density the suite declares (rlbench: sparse, dense)")
    pro.add_argument("--encode", action="store_true",
                     help="record the missing demos and encode the missing features first (default: cache only)")
    pro.add_argument("--out", type=Path, help="also write the Markdown table to this file")
    _add_common(pro, suite_required=True)
    _add_cards(pro)
    _add_compute(pro)


def _add_power(sub) -> None:
    pw = sub.add_parser("power", help="plan a comparison: power, minimum detectable difference or episodes needed")
    pw.add_argument("--delta", type=float, help="B - A as a success fraction (0.05 = 5 points)")
    pw.add_argument("--episodes", type=int, help="paired episodes per comparison (per task, or pooled)")
    pw.add_argument("--discordance", type=float,
                    help="share of episode pairs where exactly one encoder succeeds (default 0.3, see "
                         "docs/VALIDITY.md)")
    pw.add_argument("--alpha", type=float, default=0.05, help="two-sided level (default 0.05)")
    pw.add_argument("--power", type=float, default=0.8, help="power asked for (default 0.8)")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="h2r-eval", description="Score frozen visual encoders on the H2R paper's protocol.")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser)
    _add_run(sub)
    _add_demos(sub)
    _add_table(sub)
    _add_validate(sub)
    rep = sub.add_parser("report", help="write results/LEADERBOARD.md and results/leaderboard.html")
    rep.add_argument("--results", type=Path, default=Path("results"))
    rep.add_argument("--allow-mismatch", action="store_true", help="show runs with different fingerprints, marked")
    sbm = sub.add_parser("submit", help="validate an external result file and add it to results/runs/")
    sbm.add_argument("path", type=Path, help="the result JSON")
    sbm.add_argument("--results", type=Path, default=Path("results"))
    envs = sub.add_parser("envs", help="list env ids, cameras and measured expert success")
    envs.add_argument("--suite", help="only this suite")
    envs.add_argument("--tag", help="only tasks with this tag (e.g. metaworld, robosuite)")
    envs.add_argument("--episodes", type=_positive, default=20, help="expert episodes per task (default 20)")
    envs.add_argument("--env-option", type=_option, action="append", default=[], metavar="KEY=VALUE",
                      help="an env constructor option for the expert runs, e.g. action_mode=delta (rlbench)")
    envs.add_argument("--markdown", action="store_true",
                      help="print the task catalogue (docs/tasks/README.md) from the registry and the recorded "
                           "expert figures; runs nothing")
    envs.add_argument("--record", action="store_true",
                      help="store the measured expert figures for the catalogue (h2r_eval/expert_figures.json)")
    envs.add_argument("--no-progress", action="store_true")
    _add_cards(sub.add_parser("encoders", help="list registered encoders and whether their weights are present"))
    sub.add_parser("policies", help="list registered policies and their settings (defaults)")
    doc = sub.add_parser("doctor", help="check GL, pinned versions, disk, CUDA; measure env speed per suite")
    doc.add_argument("--suite", action="append", dest="suites", metavar="SUITE",
                     help="measure only this suite (repeatable; default: every suite)")
    doc.add_argument("--no-speed", action="store_true", help="skip the per-suite speed measurement")
    _add_pretrain(sub)
    _add_probe(sub)
    _add_power(sub)
    parser.set_defaults(command_names=tuple(sub.choices))
    return parser


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the main thread is, so that it unwinds as Ctrl-C does: files already
    written stay, workers are stopped, and the command says so in one line."""


def _raise_terminated(signum, frame) -> None:
    raise Terminated()


def main(argv: list[str] | None = None) -> int:
    if threading.current_thread() is not threading.main_thread():
        return _main(argv)
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        return _main(argv)
    finally:
        signal.signal(signal.SIGTERM, previous)


def _main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    if argv and argv[0] not in parser.get_default("command_names") and argv[0] not in ("-h", "--help"):
        argv = ["run", *argv]
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    threads = _cap_threads()
    t0 = time.perf_counter()
    try:
        return _run_command(args, threads, t0)
    finally:
        from h2r_base.progress import stop_run_heartbeat

        stop_run_heartbeat()  # a command called in-process (tests, notebooks) leaves no thread speaking


def _run_command(args, threads: int, t0: float) -> int:
    from h2r_base.errors import H2RError
    from h2r_eval import numerics

    try:
        numerics.select(getattr(args, "numerics", None))  # before torch is imported: its kernels read it
        import torch

        from h2r_eval.cli import commands

        torch.set_num_threads(threads)
        numerics.apply()
        if not getattr(args, "no_progress", False):
            from h2r_base.progress import start_run_heartbeat

            start_run_heartbeat()  # in a log: a line at least every interval, between bars too
        _use_device(getattr(args, "device", None))
        _use_cards(getattr(args, "cards", []))
        rc = commands.COMMANDS[args.command](args)
    except H2RError as err:
        print(f"h2r-eval: error: {err}", file=sys.stderr)
        return 2
    except Terminated:
        print("h2r-eval: terminated (SIGTERM); rerun the same command to resume", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print("h2r-eval: interrupted; rerun the same command to resume", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into `head` and the like
        sys.stderr.close()
        return 0
    if args.command in ("run", "demos", "pretrain", "validate", "probe"):
        print(f"[h2r-eval] wall time {time.perf_counter() - t0:.1f} s")
    return rc


if __name__ == "__main__":
    sys.exit(main())
