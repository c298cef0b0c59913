"""Everything that imports pybullet: the robot model, the IK service, objects and the world."""
