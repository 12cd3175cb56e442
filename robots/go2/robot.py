"""Unitree Go2 as omninet controls it (model facts are in ``go2.xml``)."""

from ..spec import RobotSpec, leg_pose

GO2 = RobotSpec(
    name="go2",
    # authors' Go2 default pose: hips -0.05 left / +0.05 right (feet slightly inward), thighs 0.8 front /
    # 1.0 rear, calves -1.5 (docs/notes/sources.md §S1, §S11 #24)
    default_joint_pos=leg_pose((-0.05, 0.8, -1.5), (-0.05, 1.0, -1.5)),
    kp=40.0,  # paper III-A-2
    kd=1.2,  # paper III-A-2
    spawn_height=0.34,  # authors' init_state z
    nominal_height=0.34,  # authors' apex reset value and height-scan offset
    foot_radius=0.022,
    body_length=0.70,  # Unitree's published L x W x H 0.70 x 0.31 x 0.40 m
    total_mass=15.019,
    # IK pose targets (docs/notes/sources.md §S5): row A (the authors' tucked flight feet), row D (their stance feet)
    aerial_feet=((0.201, 0.144, -0.146), (-0.279, 0.144, -0.146)),
    pre_landing_feet=((0.194, 0.156, -0.316), (-0.193, 0.156, -0.316)),
    ik_hip_angle=0.04,  # authors' IK comment "go2: 4, aliengo: 6" (x 0.01 rad)
    # the straight-legged stand a trained jump policy holds on a stand command (thighs 0.58-0.65, calves -0.86 to
    # -0.96, base 0.41 m: docs/notes/design.md, "Robot models"); hips at the default angle
    stand_joint_pos=leg_pose((-0.05, 0.65, -0.92), (-0.05, 0.61, -0.86)),
    # the vendor's curve (robots/tables.py GO2_M8010) is the default; the pure line and the ideal servo are options
    motors=("unitree", "dcmotor", "ideal"),
    default_motor="unitree",
)
