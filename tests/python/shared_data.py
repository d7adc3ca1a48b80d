"""Where the tests find ../shared/ (real motion capture): VOXMOCAP_SHARED if set, else the
folder beside the repository. Tests that need it skip cleanly when it is absent."""

import os
from pathlib import Path

SHARED = Path(os.environ.get("VOXMOCAP_SHARED", Path(__file__).resolve().parents[2].parent / "shared"))
MOCAP = SHARED / "mocap"
