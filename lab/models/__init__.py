"""What the lab simulates, as data sheets and shapes: the robot (:mod:`lab.models.robot`) and
the superquadric obstacle surface (:mod:`lab.models.superquadric`)."""
