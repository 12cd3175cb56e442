"""Unitree Aliengo as omninet controls it (model facts are in ``aliengo.xml``)."""

from ..spec import OmniSchedule, RobotSpec, leg_pose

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
    # Aliengo rel_foot_pos (= FK of the default pose; docs/sources.md §S5)
    aerial_feet=((0.249, 0.136, -0.171), (-0.340, 0.136, -0.171)),
    pre_landing_feet=((0.239, 0.154, -0.305), (-0.301, 0.154, -0.299)),
    ik_hip_angle=0.06,
    # the omni chain: stage 3 straight after iteration 449 (the Go2's stage 1 to iteration 1000 settled the Aliengo
    # on one 0.53 m hop once the take-off assist was gone), ending at 750 at the entropy bonus 0.01 (300 more
    # iterations at 0.0025 lost the low and the sideways jumps) and without the Go2's stage 4; docs/training.md
    omni_schedule=OmniSchedule(tracking=450, progress=450, low_entropy=None, quiet_stand=None, stepping_stand=None,
                               total=750),
)
