"""A rollout-free probe: how much of the task state an encoder's features hold (``h2r-eval probe``).

Per task, a ridge regression from an encoder's cached demo features (the pooled features a policy
reads, every camera concatenated) to the frame's task-frame state (:meth:`h2r_envs.core.H2REnv.task_frame`
of the recorded privileged state), fit on the preset's demo seeds less the held-out ones
(:func:`probe_split`) and scored as R² (the mean over the standardised target dimensions that vary,
:func:`h2r_eval.distill.varying_dims`) on the held-out demo seeds -- never on evaluation seeds.
The ridge penalty is chosen by leave-episodes-out cross-validation on the fit seeds. Once features
are cached this takes seconds per encoder; it reads the feature cache only (``--encode`` computes
what is missing first).

State probing is what the representation-learning literature reports as predictive of policy
success; ``h2r-eval validate --ladder`` measures that here (Spearman's rho between probe R² and
rollout success over the encoders it ran) instead of assuming it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from h2r_base.devices import resolve_device
from h2r_base.errors import ConfigError
from h2r_envs.specs import TaskSpec, suite_specs

#: Ridge penalties tried, as multiples of the number of fit frames (features standardised).
ALPHAS = (1e-4, 1e-3, 1e-2, 1e-1, 1.0, 10.0)
#: Folds of the leave-episodes-out choice of the penalty.
FOLDS = 4


def probe_split(n_demos: int) -> tuple[list[int], list[int]]:
    """``(fit, held out)`` demo seeds of a preset with ``n_demos`` demos: the last fifth (at least one)
    is held out. Distillation never trains on the held-out seeds (:mod:`h2r_eval.distill`)."""
    n_held = max(1, int(round(n_demos / 5))) if n_demos > 1 else 0
    return list(range(n_demos - n_held)), list(range(n_demos - n_held, n_demos))


@dataclass
class ProbeResult:
    """R² per encoder and task, their mean per encoder, and the seconds each encoder took."""

    suite: str
    preset: str
    r2: dict[str, dict[str, float]] = field(default_factory=dict)
    seconds: dict[str, float] = field(default_factory=dict)
    seeds: dict[str, tuple[list[int], list[int]]] = field(default_factory=dict)
    """Per task, the fit and held-out seeds used (successful demos only)."""

    def mean(self, encoder: str) -> float:
        return float(np.mean(list(self.r2[encoder].values())))

    def markdown(self) -> str:
        tasks = list(dict.fromkeys(t for v in self.r2.values() for t in v))
        from h2r_envs.specs import get_spec

        lines = ["| encoder | " + " | ".join(get_spec(t).task for t in tasks) + " | mean R² | seconds |",
                 "|" + "---|" * (len(tasks) + 3)]
        for enc, per in self.r2.items():
            lines.append(f"| {enc} | " + " | ".join(f"{per[t]:.3f}" for t in tasks)
                         + f" | {self.mean(enc):.3f} | {self.seconds[enc]:.1f} |")
        held = "; ".join(f"{get_spec(t).task} fit {len(f)} / held out {len(h)}" for t, (f, h) in self.seeds.items())
        return "\n".join([*lines, "", (f"Ridge probe from cached demo features to the task-frame state; R² on held-out "
                          f"demo seeds ({held}), preset {self.preset}.")])


def _standardise(x: np.ndarray, ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    mean, std = ref.mean(0), ref.std(0)
    keep = std > 1e-6 * max(1.0, float(np.abs(ref).max()))
    return (x[:, keep] - mean[keep]) / std[keep], keep


def ridge_fit(x: np.ndarray, y: np.ndarray, alpha: float) -> tuple[np.ndarray, np.ndarray]:
    """``(W, b)`` minimising ``|y - x W - b|² + alpha |W|²`` (closed form, centred)."""
    xm, ym = x.mean(0), y.mean(0)
    xc = x - xm
    w = np.linalg.solve(xc.T @ xc + alpha * np.eye(x.shape[1]), xc.T @ (y - ym))
    return w, ym - xm @ w


def ridge_r2(x_fit: list[np.ndarray], y_fit: list[np.ndarray], x_test: np.ndarray, y_test: np.ndarray) -> float:
    """Held-out R² of a ridge probe fit on episodes ``x_fit`` / ``y_fit`` (lists, one array per episode),
    its penalty chosen by leave-episodes-out cross-validation; features and targets standardised on
    the fit frames."""
    from h2r_eval.distill import r2_score, varying_dims

    xf, yf = np.concatenate(x_fit).astype(np.float64), np.concatenate(y_fit).astype(np.float64)
    xs, kx = _standardise(xf, xf)
    ky = varying_dims(yf)  # as distillation: quantities that vary by more than simulation jitter
    ys = (yf[:, ky] - yf.mean(0)[ky]) / yf.std(0)[ky]
    if not kx.any() or not ky.any():
        return float("nan")
    sizes = np.cumsum([0] + [len(a) for a in x_fit])
    episode = np.repeat(np.arange(len(x_fit)), np.diff(sizes))
    folds: np.ndarray = np.arange(len(x_fit)) % min(FOLDS, len(x_fit))
    best, best_score = ALPHAS[0], -np.inf
    if len(x_fit) > 1:
        for a in ALPHAS:
            scores = []
            for k in range(min(FOLDS, len(x_fit))):
                test = folds[episode] == k
                w, b = ridge_fit(xs[~test], ys[~test], a * (~test).sum())
                scores.append(r2_score(ys[test], xs[test] @ w + b))
            if np.nanmean(scores) > best_score:
                best, best_score = a, float(np.nanmean(scores))
    w, b = ridge_fit(xs, ys, best * len(xs))
    xt = (x_test.astype(np.float64)[:, kx] - xf.mean(0)[kx]) / xf.std(0)[kx]
    yt = (y_test.astype(np.float64)[:, ky] - yf.mean(0)[ky]) / yf.std(0)[ky]
    return r2_score(yt, xt @ w + b)


def _demo_set(spec: TaskSpec, preset, cameras, env_options, encode: bool, progress: bool, command: str):
    from h2r_eval.data import DemoStore

    store = DemoStore()
    n = preset.n_demos
    kwargs = {"cameras": cameras, "image_size": preset.image_size, "env_options": env_options,
              "action_noise": preset.demo_action_noise, "plan_steps": preset.demo_plan_steps}
    if encode:
        return store.record(spec.env_id, list(range(n)), progress=progress, **kwargs)[0]
    found = store.find(store.expert_meta(spec.env_id, **kwargs))
    missing = [s for s in range(n) if found is None or s not in found.seeds]
    if missing:
        raise ConfigError(f"no demos of {spec.env_id} for seeds {missing[0]}..{missing[-1]} at preset {preset.name}; "
                          f"make them and their features with `{command} --encode`")
    return found


def probe(encoder_names: list[str], suite: str, *, preset, tasks: list[str] | None = None,
          env_options: dict[str, Any] | None = None, cameras: tuple[str, ...] | None = None, encode: bool = False,
          progress: bool = True, command: str | None = None) -> ProbeResult:
    """The probe's R² per encoder and task (see the module docstring).

    Raises:
        ConfigError: a demo or a feature file is not cached and ``encode`` is false (the message
            names the command that makes it), or a preset with fewer than two demos.
    """
    import encoders
    from h2r_eval.distill import task_frame_targets
    from h2r_eval.features import FeatureCache

    env_options = dict(env_options or {})
    specs = suite_specs(suite, tasks)
    labels = {name: encoders.check_encoder(name) for name in encoder_names}  # names or card files
    command = command or f"h2r-eval probe --encoder {','.join(encoder_names)} --suite {suite} --preset {preset.name}"
    cache = FeatureCache()
    plans = []
    for spec in specs:
        p = preset.for_task(spec)
        if p.n_demos < 2:
            raise ConfigError(f"the probe needs at least 2 demos per task; preset {preset.name} has {p.n_demos} "
                              f"for {spec.task}")
        cams = tuple(cameras or p.cameras or spec.default_cameras)
        plans.append((spec, p, cams, _demo_set(spec, p, cams, env_options, encode, progress, command)))
    result = ProbeResult(suite, preset.name)
    targets: dict[str, dict[int, np.ndarray]] = {}
    for spec, p, cams, demos in plans:
        good = set(demos.successful_seeds())
        fit, held = probe_split(p.n_demos)
        fit, held = [s for s in fit if s in good], [s for s in held if s in good]
        if not fit or not held:
            raise ConfigError(f"{spec.env_id}: the probe needs successful demos among both its fit and held-out seeds")
        result.seeds[spec.env_id] = (fit, held)
        targets[spec.env_id] = {s: task_frame_targets(spec, demos.episode(s).state) for s in fit + held}
    for name in encoder_names:
        t0 = time.perf_counter()
        input_sizes = {p.encoder_input_size for _, p, _, _ in plans}
        encoder = encoders.make(name, input_size=input_sizes.pop() if len(input_sizes) == 1 else None,
                                device=resolve_device(None))
        label = labels[name]
        result.r2[label] = {}
        for spec, p, cams, demos in plans:
            fit, held = result.seeds[spec.env_id]
            feats = {}
            views = cams if encoder.needs_pixels else ("state",)
            for s in fit + held:
                sha = demos.index[str(s)]["sha256"]
                parts = []
                for cam in views:
                    path = cache.path(encoder, sha, cam, demos.meta["image_size"])
                    if not path.is_file() and not encode:
                        raise ConfigError(f"no cached features of {label} for {spec.env_id} demo seed {s} ({path}); "
                                          f"make them with `{command} --encode` (or any h2r-eval run of {name} "
                                          f"on {suite} at preset {preset.name})")
                    arr = cache.cached(path, demos.index[str(s)]["length"])
                    if arr is None:  # not cached yet (--encode), or damaged (said in one line): encoded now
                        arr = cache.store(encoder, demos.episode(s), cam, demos.meta["image_size"])
                    parts.append(np.asarray(arr))
                feats[s] = np.concatenate(parts, axis=-1)
            y = targets[spec.env_id]
            result.r2[label][spec.env_id] = ridge_r2([feats[s] for s in fit], [y[s] for s in fit],
                                                    np.concatenate([feats[s] for s in held]),
                                                    np.concatenate([y[s] for s in held]))
        result.seconds[label] = time.perf_counter() - t0
    return result
