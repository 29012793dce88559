"""The robosuite side of the dual-arm replicas: two arms side by side at a table, the task's parts.

:class:`BimanualScene` is a robosuite ``TwoArmEnv`` in the ``parallel`` configuration (robosuite's
``TwoArmLift`` places its arms the same way: 0.25 m either side of the table's centre line at its
edge). Boxes are robosuite ``BoxObject``\\ s with free joints; our MJCF objects
(``h2r_envs/assets/bimanual``) are ``MujocoXMLObject``\\ s, with a free joint or, for fixtures, none
(posed per reset in the model, as robosuite's Door does). The env draws every pose from its own
generator and calls :meth:`place`; robosuite's placement samplers are not used.
"""

from __future__ import annotations

import numpy as np

from h2r_envs.bimanual.layout import ARMS, BimanualTask, Part
from h2r_envs.ur5gripper.scene import asset_path, yaw_quat

TABLE_OFFSET = np.array([0.0, 0.0, 0.8])
TABLE_SIZE = (0.8, 1.2, 0.05)
#: Each arm's base offset along y from the table's centre line (m), robosuite's ``parallel`` layout.
ARM_OFFSET = {"right": -0.25, "left": 0.25}


def scene_class():
    """The robosuite env class (built on first use so that importing this module stays light)."""
    from xml.etree import ElementTree

    from robosuite.environments.manipulation.two_arm_env import TwoArmEnv
    from robosuite.models.objects import BallObject, BoxObject, MujocoXMLObject
    from robosuite.models.tasks import ManipulationTask

    from h2r_envs.robosuite.adapter import SceneHooks, check_grasp, table_scene

    class BimanualScene(SceneHooks, TwoArmEnv):
        """Two arms, a table and the task's parts; see the module docstring."""

        def __init__(self, task: BimanualTask, **kwargs):
            self.task = task
            self.table_offset = TABLE_OFFSET
            super().__init__(env_configuration="parallel", base_types="default", **kwargs)

        def build_model(self):
            right = self.robots[0].robot_model
            arena = table_scene(right, TABLE_SIZE, TABLE_OFFSET, {"front": self.task.front_camera})
            for arm, robot in zip(ARMS, self.robots):
                base = np.array(robot.robot_model.base_xpos_offset["table"](TABLE_SIZE[0]))
                robot.robot_model.set_base_xpos(base + [0.0, ARM_OFFSET[arm], 0.0])
            self.parts = {p.name: self._part(p) for p in self.task.parts}
            self.model = ManipulationTask(mujoco_arena=arena, mujoco_robots=[r.robot_model for r in self.robots],
                                          mujoco_objects=list(self.parts.values()))
            for p in self.task.parts:
                if p.touch_site is not None:
                    self.model.sensor.append(ElementTree.Element(
                        "touch", name=f"{p.name}_touch", site=f"{self.parts[p.name].naming_prefix}{p.touch_site}"))

        @staticmethod
        def _part(p: Part):
            if p.asset is not None:
                return MujocoXMLObject(asset_path(p.asset), name=p.name, joints=None if p.fixed else "default",
                                       obj_type="all", duplicate_collision_geoms=True)
            assert p.size is not None  # a box or a ball has its half sizes
            if p.ball:
                return BallObject(name=p.name, size=[p.size[0]], rgba=[*p.rgba, 1.0], friction=(0.8, 5e-3, 1e-4),
                                  density=1500.0)
            return BoxObject(name=p.name, size=list(p.size), rgba=[*p.rgba, 1.0], friction=(1.5, 5e-3, 1e-4),
                             density=300.0)

        def bind_references(self):
            model = self.sim.model
            self.part_body = {n: model.body_name2id(o.root_body) for n, o in self.parts.items()}
            table = model.body_name2id("table")
            self.table_geoms = [model.geom_id2name(i) for i in range(model.ngeom) if model.geom_bodyid[i] == table]
            for p in self.task.parts:
                if p.rolling is not None:
                    for geom in self.parts[p.name].contact_geoms:
                        g = model.geom_name2id(geom)
                        model.geom_condim[g] = 6
                        model.geom_friction[g][2] = p.rolling
            self.touch_adr = {p.name: int(model.sensor_adr[model.sensor_name2id(f"{p.name}_touch")])
                              for p in self.task.parts if p.touch_site is not None}

        def gripper(self, arm: str):
            return self.robots[ARMS.index(arm)].gripper["right"]

        def place(self, poses: dict[str, tuple[np.ndarray, float]]) -> None:
            """Put every part's origin at ``(world position, yaw)``."""
            for name, (pos, yaw) in poses.items():
                if self.task.part(name).fixed:
                    self.sim.model.body_pos[self.part_body[name]] = pos
                    self.sim.model.body_quat[self.part_body[name]] = yaw_quat(yaw)
                else:
                    self.sim.data.set_joint_qpos(self.parts[name].joints[0], np.concatenate([pos, yaw_quat(yaw)]))

        def part_pos(self, name: str) -> np.ndarray:
            return np.array(self.sim.data.body_xpos[self.part_body[name]])

        def part_rot(self, name: str) -> np.ndarray:
            return np.array(self.sim.data.body_xmat[self.part_body[name]]).reshape(3, 3)

        def part_quat(self, name: str) -> np.ndarray:
            return np.array(self.sim.data.body_xquat[self.part_body[name]])

        def grasped(self, arm: str, name: str) -> bool:
            """``arm`` holds the part: robosuite's grasp check (both fingers' pads on it), or its gripper
            touches the part and the part touches nothing of the table (a bowl held by its wall, where
            the pads' contacts come and go)."""
            gripper, part = self.gripper(arm), self.parts[name]
            if check_grasp(self, gripper, part):
                return True
            return bool(self.check_contact(gripper, part) and not self.check_contact(part, self.table_geoms))

        def touch_grams(self, name: str) -> float:
            """The load (g) on ``name``'s touch sensor: the normal contact forces in its site over g."""
            return float(self.sim.data.sensordata[self.touch_adr[name]]) / 9.81 * 1000.0

    return BimanualScene
