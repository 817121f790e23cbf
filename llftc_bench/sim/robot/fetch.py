"""The Fetch mobile manipulator with a control mode for discrete actions.

ManiSkill's Fetch ships in the mani-skill wheel (no download). ``LLfTCFetch`` adds one
control mode, ``discrete``: absolute arm and body joint targets (a stiff body so the
torso does not sag under the arm) and an ego-centric holonomic base velocity (vx, vy,
wz), which lets the action layer cancel lateral drift (a forward-only base lets lateral
error build up). Poses in joint order of ``Fetch.arm_joint_names``.
"""
from __future__ import annotations

from copy import deepcopy

import numpy as np
from mani_skill.agents.controllers import (
    PDBaseVelControllerConfig,
    PDJointPosControllerConfig,
    PDJointPosMimicControllerConfig,
    deepcopy_dict,
)
from mani_skill.agents.registration import register_agent
from mani_skill.agents.robots.fetch import Fetch

#: arm folded against the body: the pose for driving (the "rest" pose sticks out and hits walls)
ARM_TUCK = np.array([1.32, 1.40, -0.2, 1.72, 0.0, 1.66, 0.0])
#: arm raised in front of the body, ready to reach a table top
ARM_CARRY = np.array([-0.370, -1.032, 0.695, 0.955, -0.1, 2.077, 0.0])
#: collision-free joint-space waypoints between tuck and carry (a straight line sweeps through counters)
ARM_WAYPOINTS = (np.array([1.32, -0.8, -0.2, 1.72, 0.0, 1.66, 0.0]),
                 np.array([-0.37, -0.8, 0.695, 1.72, -0.1, 1.66, 0.0]))
#: head pan, head tilt, torso lift
BODY_REST = np.array([0.0, 0.562, 0.386])
HEAD_TILT_LIMITS = (-0.76, 1.45)
ARM_LIMITS = np.array([[-1.61, 1.61], [-1.22, 1.52], [-np.inf, np.inf], [-2.25, 2.25],
                       [-np.inf, np.inf], [-2.16, 2.16], [-np.inf, np.inf]])


@register_agent()
class LLfTCFetch(Fetch):
    """Fetch plus the ``discrete`` control mode used by :mod:`llftc_bench.sim.robot.executor`."""

    uid = "llftc_fetch"

    @property
    def _controller_configs(self):
        cfgs = super()._controller_configs
        arm = PDJointPosControllerConfig(
            self.arm_joint_names, None, None, self.arm_stiffness, self.arm_damping,
            self.arm_force_limit, normalize_action=False)
        gripper = PDJointPosMimicControllerConfig(
            self.gripper_joint_names, -0.01, 0.05, self.gripper_stiffness,
            self.gripper_damping, self.gripper_force_limit,
            mimic={"r_gripper_finger_joint": {"joint": "l_gripper_finger_joint"}})
        body = PDJointPosControllerConfig(
            self.body_joint_names, None, None, 1e5, 1e4, 1e5, normalize_action=False)
        base = PDBaseVelControllerConfig(
            self.base_joint_names, lower=[-1, -1, -3.14], upper=[1, 1, 3.14],
            damping=1000, force_limit=500)
        cfgs["discrete"] = dict(arm=arm, gripper=gripper, body=body, base=base)
        return deepcopy_dict(deepcopy(cfgs))
