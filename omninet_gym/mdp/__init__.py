"""The MDP of the jump and trot tasks, one concept per module: commands, the jump tracker and its success rule
(``jump``, paper eq. 5), observations, rewards (Table I terms as free functions), terminations, domain
randomisation (Table II), training ramps (``curriculum``), the robot state the terms read, and the leg kinematics
behind the IK pose targets (``kinematics``, eq. 6)."""
