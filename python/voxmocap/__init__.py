"""voxmocap: markerless motion capture from several depth sensors.

Depth maps from calibrated sensors are segmented, fused into a 1 cm voxel grid by
carving, labelled by a random forest and turned into a 13-joint skeleton by mean shift.
The engine is C++ (voxmocap._core); this package holds the studio, the pipeline glue and
the command line.
"""

__version__ = "0.1.0"
