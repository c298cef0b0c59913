"""Where the lab's data files live (installed editable, the data sits beside the package)."""

from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
URDF_DIR = REPO_ROOT / "urdf"
SCENARIO_DIR = REPO_ROOT / "scenarios"
ROBOT_URDF = URDF_DIR / "iiwa7_gripper.urdf"
