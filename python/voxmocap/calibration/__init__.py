"""Calibration from a ball of known radius waved through the capture volume, from depth alone:
per sensor and frame the ball's centre (sphere fit on the foreground), every sensor's track
registered to the reference sensor (poses and time offsets), the floor of the empty scene
for Z up. `calibrate` returns the rig and a report; `compare_rigs` scores a rig against a
known true one (the studio's rig_true.json), `in_world_of` moves it into that rig's world frame."""

from voxmocap.calibration.calibrate import (
    CalibrationError,
    CalibrationResult,
    calibrate,
    compare_rigs,
    in_world_of,
    save_rig_atomic,
    world_alignment,
)

__all__ = ["CalibrationError", "CalibrationResult", "calibrate", "compare_rigs", "in_world_of", "save_rig_atomic",
           "world_alignment"]
