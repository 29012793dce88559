"""Scripted experts for the robomimic tasks: end-effector waypoints through the OSC pose controller.

One class per task (``<Task>Expert``, named by the task's spec) on shared waypoint machinery.

Each task is a short list of phases (approach above the object, descend, close, lift, carry, place).
Every step the expert reads the end-effector site pose and the object poses from the simulator,
aims for the phase's target pose and sends robosuite's 7-D delta action: position error / 2 cm and
the axis-angle of ``R_target R^T`` / 0.2 rad (clipped to ``[-1, 1]``, robosuite scales them to 5 cm
and 0.5 rad), gripper -1 open / +1 closed. Grasp yaw is chosen modulo the object's symmetry (90 deg
for the cube and the square nut's peg); for Square the carried nut itself is steered onto the peg.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from h2r_envs.experts.base import Expert
from h2r_envs.osc import pose_action
from h2r_envs.osc import rz as _rz
from h2r_envs.osc import wrap as _wrap
from h2r_envs.osc import yaw as _yaw

OPEN, CLOSED = -1.0, 1.0


class RobomimicExpert(Expert):
    """The shared waypoint machinery; one subclass per task implements :meth:`act`."""

    version = "1"

    def reset(self, env) -> None:
        super().reset(env)
        rs = self.env.robosuite_env
        self._rs = rs
        self._site = rs.robots[0].eef_site_id["right"]
        self._r0 = self._eef_rot().copy()  # gripper pointing down, as after reset
        self._phase, self._count = 0, 0
        self._target_rot = self._r0

    # --- state ---------------------------------------------------------------------------------
    def _eef_pos(self) -> np.ndarray:
        return np.array(self._rs.sim.data.site_xpos[self._site])

    def _eef_rot(self) -> np.ndarray:
        return np.array(self._rs.sim.data.site_xmat[self._site]).reshape(3, 3)

    def _body_rot(self, body_id: int) -> np.ndarray:
        return np.array(self._rs.sim.data.body_xmat[body_id]).reshape(3, 3)

    def _grasp_rot(self, object_yaw: float, period: float) -> np.ndarray:
        """The down-pointing gripper turned so its yaw matches ``object_yaw`` modulo ``period``."""
        return _rz(_wrap(object_yaw - _yaw(self._r0), period)) @ self._r0

    # --- control ------------------------------------------------------------------------------
    def _action(self, target: np.ndarray, rot: np.ndarray, grip: float) -> tuple[np.ndarray, float, float]:
        return pose_action(target, rot, grip, self._eef_pos(), self._eef_rot())

    def _advance(self, done: bool, min_steps: int = 0, max_steps: int = 150) -> None:
        self._count += 1
        if (done and self._count >= min_steps) or self._count >= max_steps:
            self._phase, self._count = self._phase + 1, 0

    def _pick(self, obj: np.ndarray, rot: np.ndarray, *, grasp_dz: float = 0.0):
        """Phases 0-2: above the object, down to it, close. Returns the action or ``None`` past them."""
        above = obj + np.array([0.0, 0.0, 0.10])
        if self._phase == 0:
            self._target_rot = rot
            a, e, r = self._action(above, rot, OPEN)
            self._advance(e < 0.01 and r < 0.05)
            return a
        if self._phase == 1:
            a, e, _ = self._action(obj + np.array([0.0, 0.0, grasp_dz]), self._target_rot, OPEN)
            self._advance(e < 0.006)
            return a
        if self._phase == 2:
            a, _, _ = self._action(obj + np.array([0.0, 0.0, grasp_dz]), self._target_rot, CLOSED)
            self._advance(True, min_steps=12)
            return a
        return None



class LiftExpert(RobomimicExpert):
    """Lift: grasp the cube (yaw modulo 90 degrees) and raise it 15 cm."""

    def act(self, obs: Any, info: dict[str, Any]) -> np.ndarray:
        rs = self._rs
        cube = np.array(rs.sim.data.body_xpos[rs.cube_body_id])
        a = self._pick(cube, self._grasp_rot(_yaw(self._body_rot(rs.cube_body_id)), math.pi / 2))
        if a is not None:
            return a
        a, _, _ = self._action(cube + np.array([0.0, 0.0, 0.15]), self._target_rot, CLOSED)
        return a



class MoveCanExpert(RobomimicExpert):
    """MoveCan: grasp the can from above, carry it over its bin, lower it in and let go."""

    def act(self, obs: Any, info: dict[str, Any]) -> np.ndarray:
        rs = self._rs
        can = np.array(rs.sim.data.body_xpos[rs.obj_body_id["Can"]])
        a = self._pick(can, self._r0)
        if a is not None:
            return a
        # drop point: inside the can's bin, 4 cm in from its corner nearest the robot (the bin centre
        # lies at the edge of the Panda's reach)
        goal = self._drop_point()
        carry_z = goal[2] + 0.20
        if self._phase == 3:  # lift clear of the bin walls
            a, e, _ = self._action(np.array([*self._eef_pos()[:2], carry_z]), self._target_rot, CLOSED)
            self._advance(e < 0.02)
        elif self._phase == 4:  # carry above the target bin
            a, e, _ = self._action(np.array([goal[0], goal[1], carry_z]), self._target_rot, CLOSED)
            self._advance(e < 0.015)
        elif self._phase == 5:  # lower into the bin
            a, e, _ = self._action(np.array([goal[0], goal[1], goal[2] + 0.10]), self._target_rot, CLOSED)
            self._advance(e < 0.015)
        elif self._phase == 6:  # release
            a, _, _ = self._action(np.array([goal[0], goal[1], goal[2] + 0.10]), self._target_rot, OPEN)
            self._advance(True, min_steps=8)
        else:  # back off, so the success check sees the can alone in the bin
            a, _, _ = self._action(np.array([goal[0], goal[1], carry_z]), self._target_rot, OPEN)
        return a

    def _drop_point(self) -> np.ndarray:
        rs = self._rs
        i = rs.object_to_id["can"]
        x_lo = rs.bin2_pos[0] - (rs.bin_size[0] / 2 if i in (0, 2) else 0.0)
        y_lo = rs.bin2_pos[1] - (rs.bin_size[1] / 2 if i < 2 else 0.0)
        x_hi, y_hi = x_lo + rs.bin_size[0] / 2, y_lo + rs.bin_size[1] / 2
        base = rs.robots[0].base_pos
        x = x_lo + 0.04 if abs(x_lo - base[0]) < abs(x_hi - base[0]) else x_hi - 0.04
        y = y_lo + 0.04 if abs(y_lo - base[1]) < abs(y_hi - base[1]) else y_hi - 0.04
        return np.array([x, y, rs.bin2_pos[2]])



class SquareExpert(RobomimicExpert):
    """Square: grasp the nut's handle, steer the nut itself over the peg, turn it to match, lower it."""

    def reset(self, env) -> None:
        super().reset(env)
        self._handle_site = self._rs.sim.model.site_name2id("SquareNut_handle_site")

    def act(self, obs: Any, info: dict[str, Any]) -> np.ndarray:
        rs = self._rs
        nut_id = rs.obj_body_id["SquareNut"]
        nut = np.array(rs.sim.data.body_xpos[nut_id])
        handle = np.array(rs.sim.data.site_xpos[self._handle_site])
        nut_yaw = _yaw(self._body_rot(nut_id))
        # fingers close across the handle bar, which points along the nut's x axis
        a = self._pick(handle, self._grasp_rot(nut_yaw + math.pi / 2, math.pi))
        if a is not None:
            return a
        peg = np.array(rs.sim.data.body_xpos[rs.peg1_body_id])
        table_z = rs.table_offset[2]
        # turn the carried nut so its square hole lines up with the peg (90-degree symmetry)
        turn = -_wrap(nut_yaw - _yaw(self._body_rot(rs.peg1_body_id)), math.pi / 2)
        rot = _rz(turn) @ self._eef_rot()
        eef = self._eef_pos()
        offset = peg[:2] - nut[:2]  # steer the nut itself, not the hand
        if self._phase == 3:  # lift high enough to clear the peg
            a, _e, _ = self._action(np.array([*eef[:2], table_z + 0.22]), rot, CLOSED)
            self._advance(abs(eef[2] - (table_z + 0.22)) < 0.02)
        elif self._phase == 4:  # carry the nut above the peg and align it
            a, _, r = self._action(np.array([*(eef[:2] + offset), table_z + 0.22]), rot, CLOSED)
            self._advance(bool(np.linalg.norm(offset) < 0.004 and r < 0.03), max_steps=200)
        elif self._phase == 5:  # lower the nut onto the peg
            a, _, _ = self._action(np.array([*(eef[:2] + offset), eef[2] - 0.03]), rot, CLOSED)
            self._advance(nut[2] < table_z + 0.05, max_steps=120)
        else:  # let go
            a, _, _ = self._action(np.array([*eef[:2], eef[2]]), self._eef_rot(), OPEN)
        return a
