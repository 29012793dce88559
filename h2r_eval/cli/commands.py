"""The commands behind ``h2r-eval``'s subcommands: parsed arguments in, printed results and an exit code out."""

from __future__ import annotations

from h2r_base.errors import ConfigError


def _split_tasks(values: list[str] | None) -> list[str] | None:
    if not values:
        return None
    return [t for v in values for t in v.split(",") if t]


def policy_options(args) -> dict:
    """``--option`` pairs plus the named policy flags that were given."""
    options = dict(args.option)
    named = {"mode": args.mode, "inputs": args.inputs, "temporal_ensemble": args.temporal_ensemble}
    options.update({k: v for k, v in named.items() if v is not None})
    return options


def _env_options(args) -> dict:
    """``--env-option`` pairs with ``--demo-density`` turned into the env options the suite declares for it
    (``TaskSpec.demo_densities``)."""
    env_options = dict(getattr(args, "env_option", []))
    density = getattr(args, "demo_density", None)
    if density:
        from h2r_envs.specs import all_specs, suite_specs

        specs = suite_specs(args.suite, _split_tasks(getattr(args, "tasks", None)))
        declared = sorted(set.intersection(*(set(s.demo_densities) for s in specs)))
        if density not in declared:
            having = sorted({s.suite for s in all_specs() if s.demo_densities})
            raise ConfigError(f"--demo-density {density}: {args.suite} declares "
                              + (", ".join(declared) if declared else f"no demo densities ({', '.join(having)} do)"))
        options = specs[0].demo_densities[density].options
        both = sorted(set(options) & set(env_options))
        if both:
            raise ConfigError(f"give --demo-density or --env-option {both[0]}=..., not both")
        env_options.update(options)
    return env_options


def workers(args) -> int:
    """``--workers``: N as given; ``auto`` (the default) is ``$H2R_WORKERS`` when set (the test suite sets 1),
    else the CPU threads torch may use (capped to this process's cores by the CLI), so that a 2-core
    laptop renders in 2 processes and a 16-core node in 16."""
    value = getattr(args, "workers", 1)
    if value != "auto":
        return int(value)
    import os

    env = os.environ.get("H2R_WORKERS", "").strip()
    if env:
        if not env.isdigit() or int(env) < 1:
            raise ConfigError(f"H2R_WORKERS must be a positive integer, got '{env}'")
        return int(env)
    import torch

    return max(1, torch.get_num_threads())


def _executor(args):
    """``--executor`` and its options as one ``execute(request) -> RunRecord`` (options checked now)."""
    from h2r_eval.executors import check_options, get_executor

    execute = get_executor(args.executor)
    options = {"address": args.address, "cpus_per_cell": args.cpus_per_cell, "gpus_per_cell": args.gpus_per_cell}
    check_options(args.executor, options)
    return lambda request: execute(request, **options)


def chosen_preset(args):
    """``--preset`` with its ``--preset-option`` fields pinned."""
    from h2r_eval.presets import get_preset

    return get_preset(args.preset).with_fields(**dict(getattr(args, "preset_option", [])))


def cmd_run(args) -> int:
    from h2r_eval.leaderboard_html import write_leaderboard
    from h2r_eval.pipeline import RunRequest
    from h2r_eval.report import comparison_table, markdown_table

    preset = chosen_preset(args)
    execute = _executor(args)
    env_options = _env_options(args)
    requests = [
        RunRequest(encoder=e, suite=args.suite, policy=args.policy, preset=preset, tasks=_split_tasks(args.tasks),
                   train_seeds=tuple(args.seeds) if args.seeds else None,
                   cameras=tuple(args.cameras) if args.cameras else None, lighting=args.lighting,
                   demo_lighting=args.demo_lighting, env_options=env_options,
                   end_on_success=not args.no_end_on_success, checkpoint=args.checkpoint,
                   policy_options=policy_options(args), eval_every=args.eval_every, save_policies=args.save_policies,
                   results_dir=args.results, progress=not args.no_progress, demos=args.demos,
                   workers=workers(args))
        for e in args.encoder
    ]
    if args.until_decided:
        if len(requests) != 2:
            raise ConfigError(f"--until-decided compares two encoders (--encoder A,B), got {len(requests)}")
        if args.executor != "local":
            raise ConfigError("--until-decided runs with the local executor (its looks alternate the two runs)")
    for r in requests:  # every name is checked before any work starts
        r.validate()
    records = []
    if args.until_decided:
        from h2r_eval.sequential import run_until_decided

        print(f"[h2r-eval] {requests[0].encoder_name} and {requests[1].encoder_name} on {args.suite} with {args.policy}, preset "
              f"{preset.name}, until decided", flush=True)
        done = run_until_decided(*requests, log=lambda text: print(text, flush=True))
    else:
        done = []
        for r in requests:
            print(f"[h2r-eval] {r.encoder_name} on {r.suite} with {r.policy}, preset {preset.name}", flush=True)
            done.append(execute(r))
    for rec in done:
        c = rec.data["counters"]
        wall = rec.data["timings"].get("total_s", 0.0)
        print(f"[h2r-eval] wrote {rec.path} (expert_steps={c['expert_steps']}, frames_encoded={c['frames_encoded']}, "
              f"wall time {wall:.1f} s)")
        records.append(rec.data)
    print()
    print(markdown_table(records))
    if len(records) > 1:
        print()
        print(comparison_table(records))
    paths = write_leaderboard(args.results, allow_mismatch=True)  # a run never fails on older runs' fingerprints
    print(f"\n[h2r-eval] leaderboard: {', '.join(map(str, paths))}")
    return 0


def cmd_validate(args) -> int:
    import json
    import shlex

    from h2r_base.storage import atomic_write_text
    from h2r_eval.validate import ENCODERS, ladder, ladder_markdown, validate, validity_markdown

    command = ["h2r-eval", "validate", "--suite", args.suite, "--policy", args.policy, "--preset", args.preset]
    command += ["--ladder"] if args.ladder else []
    command += ["--tasks", *args.tasks] if args.tasks else []
    command += ["--encoders", ",".join(args.encoders)] if args.encoders else []
    command += ["--demo-density", args.demo_density] if args.demo_density else []
    command += [a for k, v in args.preset_option for a in ("--preset-option", f"{k}={json.dumps(v)}")]
    command += [a for k, v in args.option for a in ("--option", f"{k}={json.dumps(v)}")]
    if args.ladder:
        rungs = ladder(args.suite, preset=chosen_preset(args), policy=args.policy, tasks=_split_tasks(args.tasks),
                        extra=tuple(args.encoders) if args.encoders is not None else None, results_dir=args.results,
                        policy_options=dict(args.option), env_options=_env_options(args),
                        progress=not args.no_progress, workers=workers(args))
        text = ladder_markdown(rungs, " ".join(map(shlex.quote, command)))
    else:
        result = validate(args.suite, preset=chosen_preset(args), policy=args.policy, tasks=_split_tasks(args.tasks),
                          encoders=tuple(args.encoders or ENCODERS), results_dir=args.results,
                          policy_options=dict(args.option), env_options=_env_options(args),
                          progress=not args.no_progress, workers=workers(args))
        text = validity_markdown(result, " ".join(map(shlex.quote, command)))
    print()
    print(text)
    if args.out is not None:
        atomic_write_text(args.out, text)
        print(f"[h2r-eval] wrote {args.out}")
    return 0


def cmd_probe(args) -> int:
    """``h2r-eval probe``: the ridge probe's held-out R² per encoder and task (:mod:`h2r_eval.probe`)."""
    import shlex

    from h2r_base.storage import atomic_write_text
    from h2r_eval.probe import probe

    preset = chosen_preset(args)
    command = ["h2r-eval", "probe", "--encoder", ",".join(args.encoder), "--suite", args.suite, "--preset", args.preset]
    command += ["--tasks", *args.tasks] if args.tasks else []
    command += ["--demo-density", args.demo_density] if args.demo_density else []
    command += [a for k, v in args.env_option for a in ("--env-option", f"{k}={v}")]
    command += [a for k, v in args.preset_option for a in ("--preset-option", f"{k}={v}")]
    result = probe(args.encoder, args.suite, preset=preset, tasks=_split_tasks(args.tasks),
                   env_options=_env_options(args), cameras=tuple(args.cameras) if args.cameras else None,
                   encode=args.encode, progress=not args.no_progress, command=" ".join(map(shlex.quote, command)))
    text = result.markdown()
    print(text)
    if args.out is not None:
        atomic_write_text(args.out, text + "\n")
        print(f"[h2r-eval] wrote {args.out}")
    return 0


def cmd_power(args) -> int:
    """``h2r-eval power``: with --delta and --episodes the power; with --episodes alone the minimum
    detectable difference; with --delta alone the episodes needed (exact McNemar)."""
    from h2r_eval.stats import DEFAULT_DISCORDANCE, mcnemar_episodes, mcnemar_mde, mcnemar_power

    if args.delta is None and args.episodes is None:
        raise ConfigError("give --delta (a success fraction, 0.05 = 5 points), --episodes, or both")
    if not 0.0 < args.alpha < 1.0:
        raise ConfigError(f"--alpha must be in (0, 1), got {args.alpha}")
    if not 0.0 < args.power < 1.0:
        raise ConfigError(f"--power must be in (0, 1), got {args.power}")
    if args.episodes is not None and args.episodes <= 0:
        raise ConfigError(f"--episodes must be a positive integer, got {args.episodes}")
    if args.delta is not None and not 0.0 < abs(args.delta) <= 1.0:
        raise ConfigError(f"--delta is a success fraction in (0, 1] (0.05 = 5 points), got {args.delta}")
    given = args.discordance is not None
    d = args.discordance if given else DEFAULT_DISCORDANCE
    if not 0.0 < d <= 1.0:
        raise ConfigError(f"--discordance is a share of episode pairs in (0, 1], got {d}")
    if given and args.delta is not None and abs(args.delta) > d:
        raise ConfigError(f"a difference of {args.delta:g} needs at least {abs(args.delta):g} of the pairs discordant; "
                          f"--discordance {d:g} is impossible with it")
    how = (f"exact McNemar, α {args.alpha:g} two-sided, discordance {d:g}"
           + ("" if given else " (the default: see docs/VALIDITY.md, Resolution)"))
    if args.delta is not None and args.episodes is not None:
        p = mcnemar_power(args.episodes, max(d, abs(args.delta)), abs(args.delta), args.alpha)
        print(f"power {p:.3f} to detect B − A = {100 * args.delta:+.1f} points over {args.episodes} paired episodes "
              f"({how})")
    elif args.episodes is not None:
        mde = mcnemar_mde(args.episodes, d, args.alpha, args.power)
        shown = "none up to 100 points" if mde is None else f"{100 * mde:.1f} points"
        print(f"minimum detectable difference: {shown} (power {args.power:g} over {args.episodes} paired episodes; "
              f"{how}, or the difference itself where larger)")
    else:
        n = mcnemar_episodes(args.delta, d, args.alpha, args.power)
        shown = "more than 1,000,000" if n is None else f"{n}"
        print(f"paired episodes per task needed: {shown} (to detect {100 * abs(args.delta):.1f} points with power "
              f"{args.power:g}; {how})")
    return 0


def cmd_import(args) -> int:
    from h2r_eval.importers import importer

    demo_set, reports = importer(args.format).import_file(
        args.path, args.env, cameras=tuple(args.cameras) if args.cameras else None, image_size=args.image_size,
        progress=not args.no_progress)
    print(f"{'demo':12s} {'steps':>6s} {'success':>8s} {'max drift':>10s} {'final drift':>12s}")
    for r in reports:
        print(f"{r.name:12s} {r.length:6d} {r.success!s:>8s} {r.max_drift:10.2e} {r.final_drift:12.2e}")
    print(f"imported {len(reports)} demos into {demo_set.directory}")
    print("drift: largest |qpos, qvel| difference between replaying the actions from the first recorded state "
          "and the recorded states")
    return 0


def cmd_demos(args) -> int:
    if args.demos_command == "import":
        return cmd_import(args)
    from h2r_envs.specs import suite_specs
    from h2r_eval.data import DemoStore

    preset = chosen_preset(args)
    specs = suite_specs(args.suite, _split_tasks(args.tasks))
    if args.demos_command == "export":
        for spec in specs:
            if (args.to / spec.task).exists():
                raise ConfigError(f"export target {args.to / spec.task} already exists; choose a new --to")
    store = DemoStore()
    for spec in specs:
        task_preset = preset.for_task(spec)
        cams = tuple(args.cameras) if args.cameras else spec.default_cameras
        demo_set, steps = store.record(spec.env_id, list(range(args.n or task_preset.n_demos)), cameras=cams,
                                       image_size=task_preset.image_size, progress=not args.no_progress,
                                       workers=workers(args), action_noise=task_preset.demo_action_noise,
                                       plan_steps=task_preset.demo_plan_steps)
        ok = len(demo_set.successful_seeds())
        print(f"{spec.env_id}: {len(demo_set.seeds)} demos ({ok} successful), {steps} new expert steps, {demo_set.directory}")
        if args.demos_command == "export":
            from h2r_eval.export import export_lerobot

            target = args.to / spec.task
            ds = export_lerobot(demo_set, target, progress=not args.no_progress)
            print(f"  exported {ds.num_episodes} episodes, {ds.num_frames} frames to {target}")
    return 0


def cmd_envs(args) -> int:
    from h2r_envs.core import check_choice
    from h2r_envs.specs import all_specs, suite_specs, tags
    from h2r_eval.expert_stats import measure_expert

    if args.markdown:
        from h2r_eval.catalogue import catalogue_markdown

        print(catalogue_markdown(), end="")
        return 0
    specs = suite_specs(args.suite, extended=True) if args.suite else all_specs()
    if args.tag:
        check_choice("tag", args.tag, tags())
        specs = [s for s in specs if args.tag in s.tags]
    options = dict(args.env_option)
    if options:
        from h2r_envs.core import check_env_options

        for spec in specs:
            check_env_options(spec, options)
    shown = "".join(f" {k}={v}" for k, v in options.items())
    print(f"{'id':34s} {'cameras (default first)':44s} expert success (seeds 0..{args.episodes - 1}){shown}")
    for spec in specs:
        stats = measure_expert(spec.env_id, args.episodes, progress=not args.no_progress, env_options=options)
        cams = list(spec.default_cameras) + [c for c in spec.cameras if c not in spec.default_cameras]
        print(f"{spec.env_id:34s} {','.join(cams):44s} {stats['successes']}/{stats['episodes']} "
              f"({100 * stats['rate']:.0f}%), mean length {stats['mean_length']:.0f}, {stats['ms_per_step']:.2f} ms/step, "
              f"{stats['s_per_episode']:.2f} s/episode",
              flush=True)
        if args.record:
            from h2r_eval.catalogue import FIGURES, record_figures

            record_figures(spec.env_id, options, stats)
    if args.record:
        print(f"[h2r-eval] recorded in {FIGURES}; regenerate the catalogue: h2r-eval envs --markdown > docs/tasks/README.md")
    return 0


def cmd_distill(args) -> int:
    """``h2r-eval pretrain --preset distilled-vit-tiny --suite S [--fraction F]``."""
    from h2r_envs.core import check_env_options
    from h2r_envs.specs import suite_specs
    from h2r_eval.distill import distill

    if not args.suite:
        raise ConfigError("--preset distilled-vit-tiny needs --suite: the suite whose demos and state it learns")
    options = _env_options(args)
    for spec in suite_specs(args.suite):
        check_env_options(spec, options)
    report = distill(args.suite, args.fraction if args.fraction is not None else 1.0, env_options=options,
                     progress=not args.no_progress, workers=workers(args))
    if report.get("cached"):
        print(f"[h2r-eval] {report['name']} already built: {report['weights']}")
    else:
        print(f"[h2r-eval] {report['name']}: {report['step']} of {report['recipe']['steps']} steps, loss "
              f"{report['loss_first']:.4f} -> {report['loss_last_mean']:.4f}")
    per_task = ", ".join(f"{k.split('/')[-1]} {v:.3f}" for k, v in report["heldout_r2"].items())
    print(f"[h2r-eval] the probe's R² on held-out demo seeds: {per_task}; mean {report['heldout_r2_mean']:.3f}")
    print(f"[h2r-eval] card {report['card']}")
    return 0


def cmd_pretrain(args) -> int:
    from h2r_eval.pretraining import SIM_MAE_TINY_MAX_RATIO, pretrain

    if args.preset == "distilled-vit-tiny":
        return cmd_distill(args)
    for flag, value in (("--suite", args.suite), ("--fraction", args.fraction), ("--demo-density", args.demo_density),
                        ("--env-option", args.env_option)):
        if value:
            raise ConfigError(f"{flag} is an option of --preset distilled-vit-tiny, not of --preset {args.preset}")

    from h2r_base.devices import resolve_device

    # the log's first line at once: what runs, where (the first progress line follows within 30 s)
    what = ("the default encoder: expert demos of CortexBench's tasks, then MAE on their frames"
            if args.preset == "sim-mae-tiny" else f"on {args.data}")
    method = "mae" if args.preset == "sim-mae-tiny" else args.method
    print(f"[h2r-eval] pretrain {method} {args.preset} on {resolve_device(None)}: {what}", flush=True)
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


def cmd_encoders(args) -> int:
    import encoders

    print(f"{'name':18s} {'architecture':27s} {'weights':11s} where / source")
    for e in encoders.available():
        state = "unsupported" if e.status != "ok" else "present" if e.weights_available else "missing"
        where = e.weights_path or e.source
        print(f"{e.name:18s} {e.architecture:27s} {state:11s} {where}")
        if e.weights_path and not e.weights_available and e.status == "ok":
            print(f"{'':58s} source: {e.source}")
    return 0


def cmd_policies(args) -> int:
    from h2r_eval.policies import get_policy, policy_names

    for name in policy_names():
        spec = get_policy(name)
        print(f"{name}: {spec.summary}")
        defaults = spec.config().as_dict()
        print("    " + ", ".join(f"{k}={v!r}" for k, v in defaults.items()))
    return 0


def cmd_doctor(args) -> int:
    from h2r_eval.doctor import run_doctor

    if args.suites:
        import h2r_envs
        from h2r_base.errors import UnknownNameError

        for suite in args.suites:
            if suite not in h2r_envs.suites():
                raise UnknownNameError("suite", suite, h2r_envs.suites())
    return run_doctor(speed=not args.no_speed, suites=args.suites)


def cmd_report(args) -> int:
    from pathlib import Path

    from h2r_eval.leaderboard_html import write_leaderboard

    if not Path(args.results).is_dir():
        raise ConfigError(f"no results folder {args.results} (h2r-eval run writes one; --results names it)")
    for path in write_leaderboard(args.results, allow_mismatch=args.allow_mismatch):
        print(f"wrote {path}")
    return 0


def cmd_table(args) -> int:
    from h2r_eval.tables import get_table_spec
    from h2r_eval.tables.build import build_table
    from h2r_eval.tables.listing import list_tables
    from h2r_eval.tables.render import render

    if args.list:
        print(list_tables(), end="")
        return 0
    if not args.table:
        raise ConfigError("name a table (h2r-eval table il_res) or pass --list")
    build = build_table(get_table_spec(args.table), preset=args.preset, rows=args.rows, policy=args.policy,
                        groups=args.groups,
                        stand_ins=dict(args.stand_in), results_dir=args.results, select=args.select,
                        eval_every=args.eval_every, run_missing=not args.no_run, allow_mismatch=args.allow_mismatch,
                        progress=not args.no_progress, execute=_executor(args))
    text = render(build, args.format)
    from h2r_base.storage import atomic_write_text

    atomic_write_text(args.results / "tables" / f"{args.table}.json", render(build, "json"))  # for the leaderboard
    if args.out:
        atomic_write_text(args.out, text)
    print(text, end="")
    return 0


def cmd_submit(args) -> int:
    from h2r_eval.submit import submit

    print(f"added {submit(args.path, args.results)}")
    return 0


COMMANDS = {"doctor": cmd_doctor, "run": cmd_run, "demos": cmd_demos, "table": cmd_table, "report": cmd_report, "submit": cmd_submit,
            "envs": cmd_envs, "encoders": cmd_encoders, "policies": cmd_policies, "pretrain": cmd_pretrain,
            "validate": cmd_validate, "probe": cmd_probe, "power": cmd_power}
