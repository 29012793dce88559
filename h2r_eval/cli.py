"""``h2r-eval``: the command line of the harness.

    h2r-eval --encoder E[,E2,...] --suite S --policy P [--tasks T ...] [--seeds 0,1,2] [--preset quick]
             [--mode frozen|finetune] [--inputs pooled|tokens] [--temporal-ensemble C] [--save-policies DIR]
    h2r-eval demos record --suite S [--tasks T ...] [--n N] [--preset P]
    h2r-eval demos export --suite S --tasks T [--n N] --to DIR
    h2r-eval demos import robomimic FILE --env h2r/Robomimic-Lift-v0 [--cameras C] [--image-size 84]
    h2r-eval report
    h2r-eval envs [--suite S] [--episodes 20]
    h2r-eval encoders

Bad input (an unknown name, a bad value) prints one line naming the valid choices and exits 2.
"""

from __future__ import annotations

import argparse
import os
import sys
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
        return [int(t) for t in _csv_list(text)]
    except ValueError:
        raise argparse.ArgumentTypeError(f"seeds must be comma-separated integers, got '{text}'") from None


def _positive(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        v = -1
    if v <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got '{text}'")
    return v


def _split_tasks(values: list[str] | None) -> list[str] | None:
    if not values:
        return None
    return [t for v in values for t in _csv_list(v)]


def _add_common(p: argparse.ArgumentParser, *, suite_required: bool) -> None:
    p.add_argument("--suite", required=suite_required, help="suite name, e.g. cortexbench")
    p.add_argument("--tasks", nargs="+", help="task names (Assembly) or ids; default: the whole suite")
    p.add_argument("--preset", default="quick", help="paper | quick | smoke (default: quick)")
    p.add_argument("--cameras", type=_csv_list, help="comma-separated cameras (default: each task's own)")
    p.add_argument("--no-progress", action="store_true", help="hide progress bars")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="h2r-eval", description="Score frozen visual encoders on the H2R paper's protocol.")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser)

    run = sub.add_parser("run", help="demos -> features -> policy -> evaluation -> results (the default)")
    run.add_argument("--encoder", required=True, type=_csv_list, help="encoder name(s), comma-separated")
    run.add_argument("--policy", default="bc", help="policy: bc | dp | act (default: bc)")
    run.add_argument("--seeds", type=_seeds, help="training seeds, e.g. 0,1,2 (default: the preset's)")
    run.add_argument("--checkpoint", help="weights file for the encoder")
    run.add_argument("--lighting", default="default", help="evaluation lighting: default | disturbed | randomized")
    run.add_argument("--no-end-on-success", action="store_true", help="run episodes to the step limit")
    run.add_argument("--results", type=Path, default=Path("results"), help="results directory (default: results)")
    run.add_argument("--mode", default="frozen",
                     help="dp/act: frozen (cached encoder outputs, default) | finetune (encoder trained inside the policy)")
    run.add_argument("--inputs", default="pooled", help="act, frozen: pooled vectors (default) | tokens (spatial tokens)")
    run.add_argument("--temporal-ensemble", type=float, metavar="COEFF",
                     help="act: temporal ensembling with this coefficient (ACT used 0.01); default: whole chunks")
    run.add_argument("--save-policies", type=Path, metavar="DIR",
                     help="dp/act: save each trained policy under DIR/<run id>/<task>-seed<k> (lerobot format + card)")
    _add_common(run, suite_required=True)

    demos = sub.add_parser("demos", help="the demo store")
    dsub = demos.add_subparsers(dest="demos_command", required=True, parser_class=_Parser)
    rec = dsub.add_parser("record", help="record expert demos into the demo store")
    rec.add_argument("--n", type=_positive, help="demos per task (default: the preset's)")
    _add_common(rec, suite_required=True)
    exp = dsub.add_parser("export", help="export recorded demos to a LeRobotDataset")
    exp.add_argument("--n", type=_positive, help="demos per task (default: the preset's)")
    exp.add_argument("--to", type=Path, required=True, help="target directory (one subfolder per task)")
    _add_common(exp, suite_required=True)

    imp = dsub.add_parser("import", help="import demos recorded elsewhere (robomimic HDF5) into the demo store")
    imp.add_argument("format", help="file format: robomimic")
    imp.add_argument("path", type=Path, help="the file to import")
    imp.add_argument("--env", required=True, help="target env id, e.g. h2r/Robomimic-Lift-v0")
    imp.add_argument("--cameras", type=_csv_list, help="cameras to re-render (default: the task's)")
    imp.add_argument("--image-size", type=_positive, default=84, help="re-rendered frame side (default 84)")
    imp.add_argument("--no-progress", action="store_true")

    rep = sub.add_parser("report", help="write results/LEADERBOARD.md from results/runs/*.json")
    rep.add_argument("--results", type=Path, default=Path("results"))

    envs = sub.add_parser("envs", help="list env ids, cameras and measured expert success")
    envs.add_argument("--suite", help="only this suite")
    envs.add_argument("--episodes", type=_positive, default=20, help="expert episodes per task (default 20)")
    envs.add_argument("--no-progress", action="store_true")

    sub.add_parser("encoders", help="list registered encoders and whether their weights are present")

    pre = sub.add_parser("pretrain", help="MAE / R3M pre-training (or build the default sim-mae-tiny)")
    pre.add_argument("--method", default="mae", help="mae | r3m (default: mae)")
    pre.add_argument("--preset", default="smoke", help="paper | smoke | sim-mae-tiny (default: smoke)")
    pre.add_argument("--data", help="frame folders / video files folder, or an h2r demo store")
    pre.add_argument("--labels", help="labels file: SSv2's label JSON or {video_id: text}")
    pre.add_argument("--arch", dest="architecture", help="encoder architecture, e.g. timm:vit_base_patch16_224")
    pre.add_argument("--out", help="output folder (default: $H2R_HOME/pretrain/<method>-<preset>)")
    pre.add_argument("--steps", type=_positive, help="optimiser steps (overrides the preset)")
    pre.add_argument("--batch-size", type=_positive, help="batch size (overrides the preset)")
    pre.add_argument("--lr", type=float, help="peak learning rate (overrides the preset)")
    pre.add_argument("--image-size", type=_positive, help="training frame size (overrides the preset)")
    pre.add_argument("--text-encoder", help="R3M: local Hugging Face model folder (default: hashed bag of words)")
    pre.add_argument("--no-progress", action="store_true")
    return parser


def _cmd_run(args) -> int:
    from h2r_eval.pipeline import RunRequest, run
    from h2r_eval.presets import get_preset
    from h2r_eval.report import markdown_table, write_leaderboard

    preset = get_preset(args.preset)
    requests = [
        RunRequest(encoder=e, suite=args.suite, policy=args.policy, preset=preset, tasks=_split_tasks(args.tasks),
                   train_seeds=tuple(args.seeds) if args.seeds else None,
                   cameras=tuple(args.cameras) if args.cameras else None, lighting=args.lighting,
                   end_on_success=not args.no_end_on_success, checkpoint=args.checkpoint,
                   mode=args.mode, inputs=args.inputs, temporal_ensemble=args.temporal_ensemble,
                   save_policies=args.save_policies, results_dir=args.results, progress=not args.no_progress)
        for e in args.encoder
    ]
    for r in requests:  # every name is checked before any work starts
        r.validate()
    records = []
    for r in requests:
        print(f"[h2r-eval] {r.encoder} on {r.suite} with {r.policy}, preset {preset.name}", flush=True)
        rec = run(r)
        c = rec.data["counters"]
        wall = rec.data["timings"].get("total_s", 0.0)
        print(f"[h2r-eval] wrote {rec.path} (expert_steps={c['expert_steps']}, frames_encoded={c['frames_encoded']}, "
              f"wall time {wall:.1f} s)")
        records.append(rec.data)
    print()
    print(markdown_table(records))
    print(f"\n[h2r-eval] leaderboard: {write_leaderboard(args.results)}")
    return 0


def _cmd_import(args) -> int:
    from h2r_eval.importers import IMPORT_FORMATS, import_robomimic
    from h2r_envs.core import check_choice

    check_choice("import format", args.format, IMPORT_FORMATS)
    demo_set, reports = import_robomimic(args.path, args.env, cameras=tuple(args.cameras) if args.cameras else None,
                                         image_size=args.image_size, progress=not args.no_progress)
    print(f"{'demo':12s} {'steps':>6s} {'success':>8s} {'max drift':>10s} {'final drift':>12s}")
    for r in reports:
        print(f"{r.name:12s} {r.length:6d} {str(r.success):>8s} {r.max_drift:10.2e} {r.final_drift:12.2e}")
    print(f"imported {len(reports)} demos into {demo_set.directory}")
    print("drift: largest |qpos, qvel| difference between replaying the actions from the first recorded state "
          "and the recorded states")
    return 0


def _cmd_demos(args) -> int:
    if args.demos_command == "import":
        return _cmd_import(args)
    from h2r_eval.data import DemoStore
    from h2r_eval.presets import get_preset
    from h2r_envs.specs import suite_specs

    preset = get_preset(args.preset).for_suite(args.suite)
    specs = suite_specs(args.suite, _split_tasks(args.tasks))
    n = args.n or preset.n_demos
    if args.demos_command == "export":
        from h2r_eval.export import export_lerobot

        for spec in specs:
            if (args.to / spec.task).exists():
                from h2r_envs.errors import ConfigError

                raise ConfigError(f"export target {args.to / spec.task} already exists; choose a new --to")
    store = DemoStore()
    for spec in specs:
        cams = tuple(args.cameras) if args.cameras else spec.default_cameras
        demo_set, steps = store.record(spec.env_id, list(range(n)), cameras=cams, image_size=preset.image_size,
                                       progress=not args.no_progress)
        ok = len(demo_set.successful_seeds())
        print(f"{spec.env_id}: {len(demo_set.seeds)} demos ({ok} successful), {steps} new expert steps, {demo_set.directory}")
        if args.demos_command == "export":
            target = args.to / spec.task
            ds = export_lerobot(demo_set, target, progress=not args.no_progress)
            print(f"  exported {ds.num_episodes} episodes, {ds.num_frames} frames to {target}")
    return 0


def _cmd_envs(args) -> int:
    from h2r_eval.expert_stats import measure_expert
    from h2r_envs.specs import SPECS, suite_specs

    specs = suite_specs(args.suite) if args.suite else list(SPECS)
    print(f"{'id':34s} {'cameras (default first)':44s} expert success (seeds 0..{args.episodes - 1})")
    for spec in specs:
        stats = measure_expert(spec.env_id, args.episodes, progress=not args.no_progress)
        cams = list(spec.default_cameras) + [c for c in spec.cameras if c not in spec.default_cameras]
        print(f"{spec.env_id:34s} {','.join(cams):44s} {stats['successes']}/{stats['episodes']} "
              f"({100 * stats['rate']:.0f}%), mean length {stats['mean_length']:.0f}, {stats['ms_per_step']:.2f} ms/step, "
              f"{stats['s_per_episode']:.2f} s/episode",
              flush=True)
    return 0


def _cmd_pretrain(args) -> int:
    from encoders.pretrain.run import SIM_MAE_TINY_MAX_RATIO, pretrain

    report = pretrain(args.method, args.preset, data=args.data, labels=args.labels, out_dir=args.out,
                      text_encoder=args.text_encoder, progress=not args.no_progress, architecture=args.architecture,
                      steps=args.steps, batch_size=args.batch_size, lr=args.lr, image_size=args.image_size)
    if report.get("cached"):
        print(f"[h2r-eval] sim-mae-tiny already built: {report['weights']}")
    else:
        print(f"[h2r-eval] {report.get('steps')} steps, loss {report.get('loss_first'):.4f} -> "
              f"{report.get('loss_last_mean'):.4f}; weights {report['weights']}")
    if report.get("heldout_loss_init") is not None:
        ratio = report["heldout_loss_final"] / report["heldout_loss_init"]
        verdict = "PASS" if ratio < SIM_MAE_TINY_MAX_RATIO else "FAIL"
        print(f"[h2r-eval] held-out reconstruction loss {report['heldout_loss_final']:.4f} vs "
              f"{report['heldout_loss_init']:.4f} at random init: ratio {ratio:.3f} "
              f"(target < {SIM_MAE_TINY_MAX_RATIO}): {verdict}")
    if "card" in report:
        print(f"[h2r-eval] card {report['card']}")
    return 0


def _cmd_encoders(args) -> int:
    import encoders

    print(f"{'name':18s} {'architecture':27s} {'weights':11s} where / source")
    for e in encoders.available():
        state = "unsupported" if e.status != "ok" else "present" if e.weights_available else "missing"
        where = e.weights_path or e.source
        print(f"{e.name:18s} {e.architecture:27s} {state:11s} {where}")
        if e.weights_path and not e.weights_available and e.status == "ok":
            print(f"{'':58s} source: {e.source}")
    return 0


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    commands = {"run", "demos", "report", "envs", "encoders", "pretrain"}
    if argv and argv[0] not in commands and argv[0] not in ("-h", "--help"):
        argv = ["run", *argv]
    args = build_parser().parse_args(argv)
    if args.command is None:
        build_parser().print_help()
        return 2
    threads = _cap_threads()
    from h2r_envs.errors import H2RError

    t0 = time.perf_counter()
    try:
        import torch

        torch.set_num_threads(threads)
        if args.command == "run":
            rc = _cmd_run(args)
        elif args.command == "demos":
            rc = _cmd_demos(args)
        elif args.command == "report":
            from h2r_eval.report import write_leaderboard

            print(f"wrote {write_leaderboard(args.results)}")
            rc = 0
        elif args.command == "envs":
            rc = _cmd_envs(args)
        elif args.command == "pretrain":
            rc = _cmd_pretrain(args)
        else:
            rc = _cmd_encoders(args)
    except H2RError as err:
        print(f"h2r-eval: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("h2r-eval: interrupted; rerun the same command to resume", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into `head` and the like
        sys.stderr.close()
        return 0
    if args.command in ("run", "demos", "pretrain"):
        print(f"[h2r-eval] wall time {time.perf_counter() - t0:.1f} s")
    return rc


if __name__ == "__main__":
    sys.exit(main())
