"""Render cost: our settings against the simulators' defaults, same run.

CortexBench (per 224x224 frame):

For each CortexBench task, both envs step with the same actions and each frame's render call is
timed: ours (``MujocoCameras``: no multisampling, shadows, reflections, skybox) and MetaWorld's own
``env.render()`` (its scene settings: 4x multisampling, 4096 shadow map). Median of 200 frames after
20 warm-up frames, the two interleaved, 3 repeats. Target: ours >= 5x faster.

Each task runs in a fresh process: gymnasium's offscreen viewer renders black frames once an earlier
EGL context in the same process has been freed, which would flatter the peer.

Robomimic (per env step with 2 cameras, agentview + robot0_eye_in_hand at 84x84): our env's step
returning pixels against a robosuite env made with robosuite's defaults for camera observations
(``use_camera_obs=True``, its offscreen renderer with the model's multisampling and shadows), same
actions, steps interleaved. Target: ours >= 2.5x faster.

RLBench re-makes (per env step with 3 cameras, front + left_shoulder + wrist at 128x128, delta
actions): our env against the same robosuite scene (our objects and cameras) with robosuite's camera
observations on, same actions, interleaved. Target: ours >= 2.5x faster.

UR5e replicas (per env step at 128x128: front + wrist with the Robotiq, front with the LEAP hand):
our env against the same robosuite scene with robosuite's camera observations on, started from our
env's state, same actions, interleaved. Target: ours >= 2.5x faster.

Dual-arm replicas (per env step with 3 cameras, front + both wrists at 128x128): the same, on the
two-arm scene. Target: ours >= 2.5x faster.

Franka Kitchen (per 224x224 frame of the ``default`` view): our env's render against
gymnasium-robotics' own ``FrankaKitchen-v1`` ``render()`` (its default camera, the same pose; the
kitchen model's 8x multisampling, 4096 shadow map, four lights), both envs stepping the same actions.
The peer takes ~1 s a frame here, so at most 30 frames per repeat. Target: ours >= 5x faster.

    python bench/render.py [--suite cortexbench|robomimic|rlbench|ur5gripper|ur5leap|dualfranka|dualur5e|kitchen]
                           [--size 224] [--frames 200]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys

import numpy as np
from common import fmt, interleaved_ms

import h2r_envs


def measure(env_id: str, size: int, frames: int, repeats: int) -> dict:
    import gymnasium as gym
    from metaworld.env_dict import ALL_V3_ENVIRONMENTS

    import h2r_envs
    from h2r_envs.cortexbench.metaworld_adapter import draw_placements_at_reset

    spec = h2r_envs.get_spec(env_id)
    ours = gym.make(env_id, cameras=("corner2",), image_size=size)
    ours.reset(seed=0)
    peer = ALL_V3_ENVIRONMENTS[spec.params.env_name](
        render_mode="rgb_array", camera_name="corner2", width=size, height=size
    )
    draw_placements_at_reset(peer)
    peer.reset()
    peer.render()  # creates MetaWorld's offscreen viewer
    viewer = peer.mujoco_renderer.viewer
    base = ours.unwrapped
    rng = np.random.default_rng(0)

    def step_both():
        a = rng.uniform(-1, 1, 4).astype(np.float32)
        for env in (ours, peer):
            *_, trunc, _ = env.step(a)
            if trunc:
                env.reset()

    return _frames_side_by_side(lambda: base._render_camera("corner2"), peer, viewer, step_both, frames, repeats)


def _frames_side_by_side(render_ours, peer, viewer, step_both, frames: int, repeats: int) -> dict:
    """ms per frame of ``render_ours()`` and of the gymnasium ``peer.render()`` (whose offscreen
    ``viewer`` exists), interleaved, ``step_both()`` before every pair; both checked not blank."""

    def render_peer():
        # gymnasium makes its context current only when it holds two viewers; with our renderer in
        # the same process the peer must do it itself, as any second renderer would.
        viewer.make_context_current()
        return peer.render()

    ours_ms, peer_ms, _ = interleaved_ms(render_ours, render_peer, frames=frames, repeats=repeats, between=step_both)
    assert render_ours().mean() > 10 and render_peer().mean() > 10, "a renderer returned a blank frame"
    return {"ours": ours_ms, "peer": peer_ms}


def measure_kitchen(env_id: str, size: int, frames: int, repeats: int) -> dict:
    import gymnasium as gym

    import h2r_envs
    from h2r_envs.kitchen.env import _kitchen_module

    spec = h2r_envs.get_spec(env_id)
    ours = gym.make(env_id, cameras=("default",), image_size=size)
    ours.reset(seed=0)
    km = _kitchen_module()
    peer = km.KitchenEnv(tasks_to_complete=[spec.params.element], render_mode="rgb_array", width=size, height=size)
    peer.reset(seed=0)
    peer.render()  # creates gymnasium's offscreen viewer
    viewer = peer.robot_env.mujoco_renderer.viewer
    base = ours.unwrapped
    rng = np.random.default_rng(0)

    def step_both():
        a = rng.uniform(-0.3, 0.3, 9).astype(np.float32)
        ours.step(a)
        peer.step(a.astype(np.float64))

    return _frames_side_by_side(lambda: base._render_camera("default"), peer, viewer, step_both, frames, repeats)


def measure_robomimic(env_id: str, frames: int, repeats: int) -> dict:
    import gymnasium as gym

    import h2r_envs
    from h2r_envs.robomimic.robosuite_setup import ROBOSUITE_KWARGS, make_robosuite
    from h2r_envs.robosuite.adapter import seeded_global_numpy

    spec = h2r_envs.get_spec(env_id)
    ours = gym.make(env_id, cameras=("agentview", "robot0_eye_in_hand"), image_size=84)
    ours.reset(seed=0)
    peer = make_robosuite(spec.task, has_offscreen_renderer=True, use_camera_obs=True, hard_reset=True,
                          camera_names=list(ROBOSUITE_KWARGS["camera_names"]))
    with seeded_global_numpy(0):
        peer.reset()
    return _steps_side_by_side(ours, peer, frames, repeats, peer_camera="agentview")


def measure_rlbench(env_id: str, frames: int, repeats: int) -> dict:
    import gymnasium as gym

    import h2r_envs
    from h2r_envs.rlbench.scene import MUJOCO_CAMERA, scene_class
    from h2r_envs.robosuite.adapter import controller_config, seeded_global_numpy

    spec = h2r_envs.get_spec(env_id)
    cams = ("front", "left_shoulder", "wrist")
    ours = gym.make(env_id, action_mode="delta", cameras=cams, image_size=128)
    ours.reset(seed=0)
    with seeded_global_numpy(0):
        peer = scene_class()(spec.params, spec.task, robots="Panda", controller_configs=controller_config(),
                             control_freq=20, ignore_done=True, horizon=10**6, has_renderer=False,
                             has_offscreen_renderer=True, use_camera_obs=True, hard_reset=True,
                             camera_names=[MUJOCO_CAMERA[c] for c in cams], camera_heights=128, camera_widths=128)
        peer.reset()
    peer.place(*ours.unwrapped.robosuite_env.object_pose)
    peer.sim.forward()
    return _steps_side_by_side(ours, peer, frames, repeats)


def _steps_side_by_side(ours, peer, frames: int, repeats: int, peer_camera: str = "front") -> dict:
    """ms per step of our env (pixels) and of a robosuite env with its camera observations, same random
    actions, interleaved; both closed afterwards (``peer_camera``: one the peer renders, checked not blank)."""
    from h2r_envs.robosuite.adapter import offscreen_gl_context

    rng = np.random.default_rng(0)
    actions, last = {}, {}

    def between():
        actions["a"] = rng.uniform(-0.3, 0.3, ours.action_space.shape).astype(np.float32)

    def step_ours():
        last["ours"] = ours.step(actions["a"])[0]["pixels"]

    gl = offscreen_gl_context(peer)

    def step_peer():
        # robosuite makes its GL context current only when it creates it; with our renderer in the
        # same process it must do so before rendering, as any second renderer would.
        gl.make_current()
        last["peer"] = peer.step(actions["a"].astype(np.float64))[0]

    ours_ms, peer_ms, _ = interleaved_ms(step_ours, step_peer, frames=frames, repeats=repeats, between=between)
    assert all(v.mean() > 10 for v in last["ours"].values()), "our renderer returned a blank frame"
    assert last["peer"][f"{peer_camera}_image"].mean() > 10, "robosuite returned a blank frame"
    ours.close()
    peer.close()
    return {"ours": ours_ms, "peer": peer_ms}


def measure_ur5(env_id: str, frames: int, repeats: int) -> dict:
    import gymnasium as gym

    import h2r_envs
    from h2r_envs.robosuite.adapter import controller_config, seeded_global_numpy
    from h2r_envs.ur5gripper.scene import MUJOCO_CAMERA, scene_class

    spec = h2r_envs.get_spec(env_id)
    cams = spec.cameras  # front + wrist (gripper), front (LEAP hand)
    ours = gym.make(env_id, cameras=cams, image_size=128)
    ours.reset(seed=0)
    u = ours.unwrapped
    gripper = {} if u.gripper_type is None else {"gripper_types": u.gripper_type}
    with seeded_global_numpy(0):
        peer = scene_class()(spec.params, robots="UR5e", controller_configs=controller_config(), control_freq=20, **gripper,
                             ignore_done=True, horizon=10**6, has_renderer=False, has_offscreen_renderer=True,
                             use_camera_obs=True, hard_reset=True, camera_names=[MUJOCO_CAMERA[c] for c in cams],
                             camera_heights=128, camera_widths=128)
        peer.reset()
    mine = ours.unwrapped.robosuite_env
    for name, body in mine.fixture_body.items():  # fixtures are posed in the model, cubes in the state
        peer.sim.model.body_pos[peer.fixture_body[name]] = mine.sim.model.body_pos[body]
        peer.sim.model.body_quat[peer.fixture_body[name]] = mine.sim.model.body_quat[body]
    peer.sim.set_state_from_flattened(mine.sim.get_state().flatten())
    peer.sim.forward()
    return _steps_side_by_side(ours, peer, frames, repeats)


def measure_bimanual(env_id: str, frames: int, repeats: int) -> dict:
    import gymnasium as gym

    import h2r_envs
    from h2r_envs.bimanual.layout import MUJOCO_CAMERA
    from h2r_envs.bimanual.scene import scene_class
    from h2r_envs.robosuite.adapter import controller_config, seeded_global_numpy

    spec = h2r_envs.get_spec(env_id)
    cams = spec.cameras  # front + both wrists
    ours = gym.make(env_id, cameras=cams, image_size=128)
    ours.reset(seed=0)
    robot = ours.unwrapped.robot
    with seeded_global_numpy(0):
        peer = scene_class()(spec.params, robots=[robot, robot], controller_configs=controller_config(), control_freq=20,
                             ignore_done=True, horizon=10**6, has_renderer=False, has_offscreen_renderer=True,
                             use_camera_obs=True, hard_reset=True, camera_names=[MUJOCO_CAMERA[c] for c in cams],
                             camera_heights=128, camera_widths=128)
        peer.reset()
    mine = ours.unwrapped.robosuite_env
    for p in spec.params.parts:  # fixtures are posed in the model, the rest in the state
        if p.fixed:
            peer.sim.model.body_pos[peer.part_body[p.name]] = mine.sim.model.body_pos[mine.part_body[p.name]]
            peer.sim.model.body_quat[peer.part_body[p.name]] = mine.sim.model.body_quat[mine.part_body[p.name]]
    peer.sim.set_state_from_flattened(mine.sim.get_state().flatten())
    peer.sim.forward()
    return _steps_side_by_side(ours, peer, frames, repeats)


def _run_suite(suite: str, args) -> list[float]:
    import h2r_envs

    ratios = []
    for spec in h2r_envs.suite_specs(suite):
        out = subprocess.run(
            [sys.executable, __file__, "--task", spec.env_id, "--size", str(args.size), "--frames", str(args.frames),
             "--repeats", str(args.repeats)], capture_output=True, text=True, check=True,
        )
        res = json.loads(out.stdout.strip().splitlines()[-1])
        ratio = statistics.median(res["peer"]) / statistics.median(res["ours"])
        ratios.append(ratio)
        print(f"{spec.env_id:34s} {fmt(res['ours']):>22s} {fmt(res['peer']):>22s} {ratio:6.1f}x", flush=True)
    return ratios


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=224)
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--suite", choices=h2r_envs.suites(), help="one suite only (default: every suite with a peer)")
    ap.add_argument("--task", help=argparse.SUPPRESS)  # one task in this process (used by the driver)
    args = ap.parse_args()
    if args.task:
        if args.task.startswith("h2r/Robomimic"):
            print(json.dumps(measure_robomimic(args.task, min(args.frames, 100), args.repeats)))
        elif args.task.startswith("h2r/RLBench"):
            print(json.dumps(measure_rlbench(args.task, min(args.frames, 100), args.repeats)))
        elif args.task.startswith("h2r/Dual"):
            print(json.dumps(measure_bimanual(args.task, min(args.frames, 100), args.repeats)))
        elif args.task.startswith("h2r/Kitchen"):
            print(json.dumps(measure_kitchen(args.task, args.size, min(args.frames, 30), args.repeats)))
        elif args.task.startswith("h2r/UR5"):
            print(json.dumps(measure_ur5(args.task, min(args.frames, 100), args.repeats)))
        else:
            print(json.dumps(measure(args.task, args.size, args.frames, args.repeats)))
        return
    tables = {
        "cortexbench": (f"ms per {args.size}x{args.size} frame, corner2", "MetaWorld default", args.frames, 5.0),
        "robomimic": ("ms per env step with 2 cameras at 84x84", "robosuite default", min(args.frames, 100), 2.5),
        "rlbench": ("ms per env step with 3 cameras at 128x128 (delta actions)", "robosuite cameras",
                    min(args.frames, 100), 2.5),
        "ur5gripper": ("ms per env step with 2 cameras at 128x128", "robosuite cameras", min(args.frames, 100), 2.5),
        "ur5leap": ("ms per env step with 1 camera at 128x128", "robosuite cameras", min(args.frames, 100), 2.5),
        "dualfranka": ("ms per env step with 3 cameras at 128x128", "robosuite cameras", min(args.frames, 100), 2.5),
        "dualur5e": ("ms per env step with 3 cameras at 128x128", "robosuite cameras", min(args.frames, 100), 2.5),
        "kitchen": (f"ms per {args.size}x{args.size} frame, default view", "gymnasium-robotics", min(args.frames, 30), 5.0),
    }
    for suite in [args.suite] if args.suite else h2r_envs.suites():
        if suite not in tables:
            print(f"{suite}: no peer renderer to measure against (its simulator renders its own frames); skipped\n")
            continue
        title, peer, frames, target = tables[suite]
        print(f"{title} (median of {frames} after 20 warm-up, interleaved, {args.repeats} repeats)")
        print(f"{'task':34s} {'ours':>22s} {peer:>22s} {'ratio':>7s}")
        ratios = _run_suite(suite, args)
        print(f"min ratio {min(ratios):.1f}x (target >= {target:g}x): {'PASS' if min(ratios) >= target else 'FAIL'}\n")


if __name__ == "__main__":
    main()
