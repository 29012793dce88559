"""The robosuite side of the UR5e + Robotiq 2F-85 replicas: the arm at a table, cubes, a bowl, a box.

:class:`TabletopScene` is a robosuite ``ManipulationEnv`` with robosuite's ``UR5e`` (its default
gripper is the ``Robotiq85Gripper``). The cubes are robosuite ``BoxObject``\\ s with free joints; the
bowl and the box are our MJCF files (``h2r_envs/assets/ur5gripper``) loaded as ``MujocoXMLObject``\\ s
with no joint of their own (fixed in place, the box's lid on a hinge inside), posed per reset in
the model (``body_pos`` / ``body_quat``) as robosuite's Door does. The env draws every pose from its
own generator and calls :meth:`place`; robosuite's placement samplers are not used.
"""

from __future__ import annotations

from importlib import resources

import numpy as np

from h2r_envs.ur5gripper.tasks import Cube, TabletopTask

#: The third-person camera of the real set-up, as (position, look-at point) relative to the table's
#: top centre (m): across the table from the arm, looking down at the workspace.
FIXED_CAMERAS = {"front": ((0.22, 0.40, 0.42), (-0.08, -0.03, 0.0))}
MUJOCO_CAMERA = {"front": "front", "wrist": "robot0_eye_in_hand"}
TABLE_OFFSET = np.array([0.0, 0.0, 0.8])
TABLE_SIZE = (0.8, 1.0, 0.05)


def asset_path(name: str) -> str:
    """File path of one of our MJCF models (``ur5gripper/bowl.xml``)."""
    return str(resources.files("h2r_envs") / "assets" / name)


def yaw_quat(yaw: float) -> np.ndarray:
    """MuJoCo quaternion (w, x, y, z) of a turn by ``yaw`` about the vertical."""
    return np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of two (w, x, y, z) quaternions."""
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def scene_class():
    """The robosuite env class (built on first use so that importing this module stays light)."""
    from robosuite.environments.manipulation.manipulation_env import ManipulationEnv
    from robosuite.models.objects import BoxObject, MujocoXMLObject
    from robosuite.models.tasks import ManipulationTask

    from h2r_envs.robosuite.adapter import SceneHooks, check_grasp, table_scene

    class TabletopScene(SceneHooks, ManipulationEnv):
        """The UR5e, a table, the task's cubes and fixtures; see the module docstring."""

        def __init__(self, task: TabletopTask, **kwargs):
            self.task = task
            self.table_offset = TABLE_OFFSET
            super().__init__(base_types="default", **kwargs)

        def build_model(self):
            robot = self.robots[0].robot_model
            cameras = {**FIXED_CAMERAS, **({"front": self.task.front_camera} if self.task.front_camera else {})}
            arena = table_scene(robot, TABLE_SIZE, TABLE_OFFSET, cameras)
            self.cubes = {c.name: self._cube(c) for c in self.task.cubes}
            self.fixtures = {name: MujocoXMLObject(asset_path(f"{self.task.asset_dir}/{name}.xml"), name=name,
                                                   joints=None, obj_type="all", duplicate_collision_geoms=True)
                             for name in self.task.fixtures}
            self.model = ManipulationTask(mujoco_arena=arena, mujoco_robots=[robot],
                                          mujoco_objects=[*self.cubes.values(), *self.fixtures.values()])

        @staticmethod
        def _cube(c: Cube):
            if c.asset is not None:  # one of our objects, with a free joint
                return MujocoXMLObject(asset_path(c.asset), name=c.name, joints="default", obj_type="all",
                                       duplicate_collision_geoms=True)
            return BoxObject(name=c.name, size=[c.half] * 3, rgba=[*c.rgba, 1.0], friction=(1.5, 5e-3, 1e-4),
                             density=300.0)

        def bind_references(self):
            model = self.sim.model
            self.cube_body = {n: model.body_name2id(o.root_body) for n, o in self.cubes.items()}
            table = model.body_name2id("table")
            self.table_geoms = [model.geom_id2name(i) for i in range(model.ngeom) if model.geom_bodyid[i] == table]
            self.fixture_body = {n: model.body_name2id(o.root_body) for n, o in self.fixtures.items()}
            if "box" in self.fixtures:
                self.hinge_qpos = model.get_joint_qpos_addr("box_hinge")
                self.hinge_qvel = model.get_joint_qvel_addr("box_hinge")
                self.hinge_open = float(model.jnt_range[model.joint_name2id("box_hinge")][1])
                lid = model.body_name2id("box_lid")
                self.lid_geoms = [model.geom_id2name(i) for i in range(model.ngeom) if model.geom_bodyid[i] == lid]

        def place(self, poses: dict[str, tuple[np.ndarray, float]]) -> None:
            """Put every cube and fixture at its ``(world position of its base centre, yaw)``; the lid open."""
            for name, (pos, yaw) in poses.items():
                if name in self.cubes:
                    cube = self.task.cube(name)
                    centre = np.asarray(pos, float) + [0.0, 0.0, cube.half]
                    quat = yaw_quat(yaw)
                    if cube.lying:  # on its side: 90 degrees about x, then the yaw
                        quat = _quat_mul(quat, np.array([np.sqrt(0.5), np.sqrt(0.5), 0.0, 0.0]))
                    self.sim.data.set_joint_qpos(self.cubes[name].joints[0], np.concatenate([centre, quat]))
                else:
                    self.sim.model.body_pos[self.fixture_body[name]] = pos
                    self.sim.model.body_quat[self.fixture_body[name]] = yaw_quat(yaw)
            if "box" in self.fixtures:
                self.sim.data.qpos[self.hinge_qpos] = self.hinge_open if self.task.lid_open_at_start else 0.0
                self.sim.data.qvel[self.hinge_qvel] = 0.0

        def cube_pos(self, name: str) -> np.ndarray:
            return np.array(self.sim.data.body_xpos[self.cube_body[name]])

        def cube_rot(self, name: str) -> np.ndarray:
            return np.array(self.sim.data.body_xmat[self.cube_body[name]]).reshape(3, 3)

        def fixture_pose(self, name: str) -> tuple[np.ndarray, np.ndarray]:
            d = self.sim.data
            return np.array(d.body_xpos[self.fixture_body[name]]), np.array(d.body_xmat[self.fixture_body[name]]).reshape(3, 3)

        def hinge_angle(self) -> float:
            return float(self.sim.data.qpos[self.hinge_qpos])

        def lid_touched(self) -> bool:
            """Any gripper or hand geom touches the box lid."""
            return bool(self.check_contact(self.robots[0].gripper["right"], self.lid_geoms))

        def touches(self, name: str) -> bool:
            """Any gripper or hand geom touches the object."""
            return bool(self.check_contact(self.robots[0].gripper["right"], self.cubes[name]))

        def pinched(self, name: str) -> bool:
            """robosuite's grasp check whatever the hand: both finger pads (for the LEAP hand: the thumb and
            a finger) on the object."""
            return check_grasp(self, self.robots[0].gripper["right"], self.cubes[name])

        def grasped(self, name: str) -> bool:
            """The gripper holds the object: robosuite's check (both fingers' pads on it) for a two-finger
            gripper; for a hand (``task.hand_grasp``), any hand geom on it with the object off the table."""
            gripper, obj = self.robots[0].gripper["right"], self.cubes[name]
            if self.task.hand_grasp:
                return bool(self.check_contact(gripper, obj) and not self.check_contact(obj, self.table_geoms))
            return self.pinched(name)

    return TabletopScene
