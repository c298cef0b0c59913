"""The lab in PyBullet: the robot as loaded, the IK service, the demonstrator's hand-guiding rig,
the objects with their threads, and the world."""
