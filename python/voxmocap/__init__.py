"""voxmocap: markerless motion capture from several depth sensors.

Depth maps from calibrated sensors are segmented, fused into a 1 cm voxel grid by
carving, labelled by a random forest and turned into a 13-joint skeleton by mean shift.
The engine is C++ (voxmocap._core); this package holds the studio, the pipeline glue and
the command line, in one subpackage a step of the workflow: io, studio, training,
tracking, evaluation, cli.
"""

from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("voxmocap")
except PackageNotFoundError:  # run from a source tree that was never installed
    __version__ = "0+unknown"
