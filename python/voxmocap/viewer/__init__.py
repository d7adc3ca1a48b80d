"""The 3D viewer on rerun (pip `rerun-sdk`): datasets, sensors, voxels and skeletons."""

from voxmocap.viewer.recording import read_recording, view_dataset

__all__ = ["read_recording", "view_dataset"]
