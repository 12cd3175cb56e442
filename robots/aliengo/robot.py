"""Unitree Aliengo as omninet controls it (model facts are in ``aliengo.xml``)."""

from ..spec import RobotSpec, leg_pose

ALIENGO = RobotSpec(
    name="aliengo",
    # authors' Aliengo default pose: hips +0.06 left / -0.06 right (outward), thighs 0.9 / 1.1, calves -1.8
    default_joint_pos=leg_pose((0.06, 0.9, -1.8), (0.06, 1.1, -1.8)),
    kp=40.0,  # paper III-A-2 (authors' Aliengo config uses the same gains)
    kd=1.2,
    spawn_height=0.36,  # authors' Aliengo init_state z
    nominal_height=0.34,
    foot_radius=0.0265,
    body_length=0.647,  # trunk collision box length (no official overall length in the URDF package)
    total_mass=20.638,
    # IK pose targets: Go2's row A relative to its thigh joint, scaled by the leg length ratio 0.25 / 0.213 and put
    # back on Aliengo's thigh joints (the authors give no Aliengo flight target); the stance feet are the authors'
    # Aliengo rel_foot_pos (= FK of the default pose; docs/notes/sources.md §S5)
    aerial_feet=((0.249, 0.136, -0.171), (-0.340, 0.136, -0.171)),
    pre_landing_feet=((0.239, 0.154, -0.305), (-0.301, 0.154, -0.299)),
    ik_hip_angle=0.06,
    # the Go2's straight-legged stand angles (thighs ~0.63, calves ~-0.89: feet under the hips), on the Aliengo's
    # outward hips; where the recipe's stand-pose starts begin
    stand_joint_pos=leg_pose((0.06, 0.65, -0.92), (0.06, 0.61, -0.86)),
)
