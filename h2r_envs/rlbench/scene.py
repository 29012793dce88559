"""The robosuite side of the RLBench re-makes: a Panda at a table, one hinged object, RLBench's cameras.

:class:`HingeScene` is a robosuite ``ManipulationEnv``. The object is one of our MJCF files loaded as
a robosuite ``MujocoXMLObject`` with no joint of its own (a fixed base with a hinge inside); its
pose is set per reset in the model (``body_pos`` / ``body_quat``, as robosuite's Door does), and the
hinge starts at its upper limit -- open -- as in RLBench, where the episode's start is the open state.
"""

from __future__ import annotations

from importlib import resources

import numpy as np

from h2r_envs.rlbench.tasks import HingedTask
from h2r_envs.robosuite.adapter import SceneHooks, table_scene

#: RLBench's four fixed cameras, as (position, look-at point) relative to the table's top centre (m).
#: ``wrist`` is the Panda's own eye-in-hand camera.
FIXED_CAMERAS = {
    "front": ((0.62, 0.0, 0.45), (-0.12, 0.0, 0.12)),
    "left_shoulder": ((-0.45, 0.45, 0.65), (0.0, -0.02, 0.05)),
    "right_shoulder": ((-0.45, -0.45, 0.65), (0.0, 0.02, 0.05)),
    "overhead": ((0.2, 0.0, 0.95), (-0.1, 0.0, 0.0)),
}
MUJOCO_CAMERA = {"wrist": "robot0_eye_in_hand", **{name: name for name in FIXED_CAMERAS}}
TABLE_OFFSET = np.array([0.0, 0.0, 0.8])
TABLE_SIZE = (0.8, 1.0, 0.05)


def asset_path(name: str) -> str:
    """File path of one of our MJCF models."""
    return str(resources.files("h2r_envs") / "assets" / "rlbench" / name)


def scene_class():
    """The robosuite env class (built on first use so that importing this module stays light)."""
    from robosuite.environments.manipulation.manipulation_env import ManipulationEnv
    from robosuite.models.objects import MujocoXMLObject
    from robosuite.models.tasks import ManipulationTask

    class HingeScene(SceneHooks, ManipulationEnv):
        """A Panda, a table and one hinged object; see the module docstring."""

        def __init__(self, task: HingedTask, name: str, **kwargs):
            self.task, self.object_name = task, name
            self.table_offset = TABLE_OFFSET
            self.object_pose = (np.array([*task.center, 0.0]) + TABLE_OFFSET, 0.0)
            super().__init__(base_types="default", **kwargs)

        def build_model(self):
            robot = self.robots[0].robot_model
            arena = table_scene(robot, TABLE_SIZE, TABLE_OFFSET, FIXED_CAMERAS)
            self.hinged = MujocoXMLObject(asset_path(self.task.asset), name=self.object_name, joints=None,
                                          obj_type="all", duplicate_collision_geoms=True)
            self.model = ManipulationTask(mujoco_arena=arena, mujoco_robots=[robot], mujoco_objects=[self.hinged])

        def bind_references(self):
            model = self.sim.model
            self.object_body_id = model.body_name2id(self.hinged.root_body)
            self.hinge_joint = f"{self.object_name}_hinge"
            self.hinge_qpos = model.get_joint_qpos_addr(self.hinge_joint)
            self.hinge_qvel = model.get_joint_qvel_addr(self.hinge_joint)
            self.hinge_open = float(model.jnt_range[model.joint_name2id(self.hinge_joint)][1])
            self.tab_site = model.site_name2id(f"{self.object_name}_tab")
            part_body = model.body_name2id(f"{self.object_name}_{self.task.part_body}")
            self.part_geoms = [model.geom_id2name(i) for i in range(model.ngeom) if model.geom_bodyid[i] == part_body]

        def place(self, pos: np.ndarray, yaw: float) -> None:
            """Put the object's base at ``pos`` (world) turned by ``yaw``, the hinge open (call before forward)."""
            self.object_pose = (np.asarray(pos, float), float(yaw))
            self.sim.model.body_pos[self.object_body_id] = pos
            self.sim.model.body_quat[self.object_body_id] = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]
            self.sim.data.qpos[self.hinge_qpos] = self.hinge_open
            self.sim.data.qvel[self.hinge_qvel] = 0.0

        def hinge_angle(self) -> float:
            return float(self.sim.data.qpos[self.hinge_qpos])

        def part_touched(self) -> bool:
            """Any gripper geom touches the moving part."""
            return bool(self.check_contact(self.robots[0].gripper["right"], self.part_geoms))

        def reward(self, action=None):
            return float(self.success())

        def success(self):
            return self.hinge_open - self.hinge_angle() > self.task.success_delta

    return HingeScene
