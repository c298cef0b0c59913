"""The PyBullet side of the lab: the run's client, robot model, IK service, the demonstrator's
hand-guiding rig, object bodies, world, screw thread and the per-step runner of an execution.
Nothing outside ``lab/sim/`` imports pybullet: the execution package and the twist check reach
it only through these modules.
"""
