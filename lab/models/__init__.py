"""What the lab simulates, as data sheets: the robot (``lab.models.robot``)."""
