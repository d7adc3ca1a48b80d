"""
voxmocap engine: camera and rig types, analytic rendering, segmentation, carving.
"""
from __future__ import annotations
import collections.abc
import numpy
import numpy.typing
import typing
__all__: list[str] = ['AnalyticScene', 'BackgroundModel', 'BallDetectorConfig', 'CaptureDevice', 'CaptureRecording', 'CaptureSource', 'CarveConfig', 'CarvePolicy', 'CarveResult', 'DepthFrame', 'FOLLOW_MAX_GAP_US', 'FOREST_FORMAT_VERSION', 'FloorConfig', 'FloorPlane', 'Forest', 'ForestTrainConfig', 'ForestTrainProgress', 'FrameSet', 'GridLayout', 'GridSpec', 'Intrinsics', 'JOINT_NAMES', 'JOINT_PARENTS', 'LegContinuityConfig', 'LimbRepairConfig', 'MeanShiftConfig', 'NUM_PARTS', 'Person', 'PersonSkeleton', 'PipelineConfig', 'PipelineResult', 'PixelFeatureConfig', 'PixelForest', 'Rig', 'SegmentConfig', 'Segmentation', 'Sensor', 'SensorModelConfig', 'SensorRegistration', 'SkeletonPipeline', 'Solid', 'SourceOptions', 'SyncConfig', 'TestFamily', 'TrackRegistration', 'TrackRegistrationConfig', 'VectorIsa', 'apply_sensor_model', 'apply_sensor_model_rig', 'back_project', 'block_cells', 'body_tables_json', 'carve', 'carve_persons', 'detect_balls', 'estimate_heading', 'estimate_joints', 'fit_floor_plane', 'fit_sphere_fixed_radius', 'follow_earlier_legs', 'follows_earlier', 'forest_body_scene', 'forest_box_scene', 'grid_around_points', 'group_into_blocks', 'half_turn', 'inspect_oni_file', 'list_capture_devices', 'mean_shift_mode', 'open_dataset_source', 'open_devices', 'open_oni_files', 'open_recording', 'overlap_mask', 'pipeline_config_of_model', 'pivot_on_half_voxels', 'pixel_features', 'position_reference', 'propagate_labels', 'read_png16', 'read_png8', 'register_tracks', 'render_meshes', 'render_meshes_rig', 'rigid_align', 'run_capture', 'segment_frame_set', 'train_forest', 'train_pixel_forest', 'turn_to_heading', 'vector_kernel_available', 'vector_kernel_name', 'voxel_feature_codes', 'world_from_floor', 'write_oni_sound_prefix', 'write_png16', 'write_png8']
class Intrinsics:
    """
    Pinhole intrinsics with k1, k2, p1, p2, k3 distortion.
    """
    __hash__: typing.ClassVar[None] = None
    @staticmethod
    def from_json(text: str) -> Intrinsics:
        ...
    @staticmethod
    def xtion_default() -> Intrinsics:
        ...
    def __eq__(self, arg0: Intrinsics) -> bool:
        ...
    @typing.overload
    def __init__(self) -> None:
        """
        The Xtion / Kinect v1 defaults at 640x480.
        """
    @typing.overload
    def __init__(self, width: typing.SupportsInt | typing.SupportsIndex, height: typing.SupportsInt | typing.SupportsIndex, fx: typing.SupportsFloat | typing.SupportsIndex, fy: typing.SupportsFloat | typing.SupportsIndex, cx: typing.SupportsFloat | typing.SupportsIndex, cy: typing.SupportsFloat | typing.SupportsIndex, distortion: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(5)"] = [0.0, 0.0, 0.0, 0.0, 0.0]) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def has_distortion(self) -> bool:
        ...
    def project(self, points_camera: typing.Any) -> numpy.ndarray:
        """
        Camera-frame points (N, 3) float64 -> pixel coordinates (N, 2) (new array).
        """
    def to_json(self) -> str:
        ...
    def validate(self) -> None:
        ...
    @property
    def cx(self) -> float:
        ...
    @cx.setter
    def cx(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def cy(self) -> float:
        ...
    @cy.setter
    def cy(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def distortion(self) -> typing.Annotated[list[float], "FixedSize(5)"]:
        ...
    @distortion.setter
    def distortion(self, arg0: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(5)"]) -> None:
        ...
    @property
    def fx(self) -> float:
        ...
    @fx.setter
    def fx(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def fy(self) -> float:
        ...
    @fy.setter
    def fy(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def height(self) -> int:
        ...
    @height.setter
    def height(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def width(self) -> int:
        ...
    @width.setter
    def width(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class Sensor:
    """
    One depth sensor: name, intrinsics, world_from_camera (4x4), time offset.
    """
    def __init__(self, name: str, intrinsics: Intrinsics, world_from_camera: typing.Any, time_offset_us: typing.SupportsInt | typing.SupportsIndex = 0, device: str = '') -> None:
        ...
    def __repr__(self) -> str:
        ...
    def has_in_view(self, world_m: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"]) -> bool:
        """
        Whether a world point (3,) lies in front of the sensor and on a pixel of its image.
        """
    @property
    def camera_from_world(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 4]"]:
        ...
    @property
    def centre_m(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        ...
    @property
    def device(self) -> str:
        """
        The device's serial or URI for live capture ('' = enumeration order).
        """
    @property
    def intrinsics(self) -> Intrinsics:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def time_offset_us(self) -> int:
        ...
    @property
    def world_from_camera(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 4]"]:
        ...
class Rig:
    """
    The sensor rig (rig.json).
    """
    @staticmethod
    def from_json(text: str) -> Rig:
        ...
    @staticmethod
    def load(path: str) -> Rig:
        ...
    def __init__(self, sensors: collections.abc.Sequence[Sensor]) -> None:
        ...
    def __len__(self) -> int:
        ...
    def index_of(self, name: str) -> int:
        ...
    def save(self, path: str) -> None:
        ...
    def sensors_with_in_view(self, world_m: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"]) -> int:
        """
        How many sensors have a world point (3,) in front of them and on a pixel of their image.
        """
    def to_json(self) -> str:
        ...
    @property
    def sensors(self) -> list[Sensor]:
        ...
class DepthFrame:
    """
    One depth image (uint16 mm, 0 = no reading) with its sensor and time.
    """
    @staticmethod
    def from_json(text: str) -> DepthFrame:
        ...
    def __init__(self, sensor: str, timestamp_us: typing.SupportsInt | typing.SupportsIndex, depth_mm: typing.Any) -> None:
        """
        Copies the pixels.
        """
    def to_json(self) -> str:
        ...
    @property
    def depth_mm(self) -> numpy.ndarray:
        """
        Read-only view (H, W) uint16 of the frame's pixels.
        """
    @property
    def sensor(self) -> str:
        ...
    @property
    def timestamp_us(self) -> int:
        ...
class Solid:
    """
    An analytic solid with an object id (1..255).
    """
    @staticmethod
    def box(centre: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"], half_extents: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"], world_from_box: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 3]"] = ..., object_id: typing.SupportsInt | typing.SupportsIndex = 1) -> Solid:
        ...
    @staticmethod
    def cylinder(start: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"], end: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"], radius: typing.SupportsFloat | typing.SupportsIndex, object_id: typing.SupportsInt | typing.SupportsIndex) -> Solid:
        ...
    @staticmethod
    def plane(point: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"], normal: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"], object_id: typing.SupportsInt | typing.SupportsIndex) -> Solid:
        ...
    @staticmethod
    def sphere(centre: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"], radius: typing.SupportsFloat | typing.SupportsIndex, object_id: typing.SupportsInt | typing.SupportsIndex) -> Solid:
        ...
    def contains(self, points: typing.Any) -> typing.Any:
        """
        Whether each world point (N, 3) float64 lies inside (N,) bool.
        """
    def volume(self) -> float:
        ...
    @property
    def object_id(self) -> int:
        ...
class AnalyticScene:
    """
    A scene of analytic solids, ray cast into depth images.
    """
    def __init__(self, solids: collections.abc.Sequence[Solid]) -> None:
        ...
    def render(self, sensor: Sensor, max_range_m: typing.SupportsFloat | typing.SupportsIndex = 10.0) -> tuple[numpy.ndarray, numpy.ndarray]:
        """
        (depth_mm (H, W) uint16, object_ids (H, W) uint8), new arrays: exact depth along the optical axis rounded to mm, 0 where nothing is hit.
        """
    @property
    def solids(self) -> list[Solid]:
        ...
class BackgroundModel:
    """
    Per-pixel median depth of the empty scene.
    """
    def __init__(self, width: typing.SupportsInt | typing.SupportsIndex, height: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def add(self, depth_mm: typing.Any) -> None:
        """
        Adds one (H, W) uint16 frame of the empty scene (copied).
        """
    def finalize(self, min_valid_fraction: typing.SupportsFloat | typing.SupportsIndex = 0.5) -> None:
        ...
    @property
    def depth_mm(self) -> numpy.ndarray:
        """
        Read-only view (H, W) uint16 of the background, 0 = unknown.
        """
    @property
    def finalized(self) -> bool:
        ...
    @property
    def num_frames(self) -> int:
        ...
class SegmentConfig:
    """
    Parameters of foreground segmentation and person matching.
    """
    def __init__(self) -> None:
        ...
    def validate(self) -> None:
        ...
    @property
    def depth_jump_m(self) -> float:
        ...
    @depth_jump_m.setter
    def depth_jump_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def depth_jump_per_m2(self) -> float:
        ...
    @depth_jump_per_m2.setter
    def depth_jump_per_m2(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def margin_m(self) -> float:
        ...
    @margin_m.setter
    def margin_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def margin_per_m2(self) -> float:
        ...
    @margin_per_m2.setter
    def margin_per_m2(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def match_radius_m(self) -> float:
        ...
    @match_radius_m.setter
    def match_radius_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_persons(self) -> int:
        ...
    @max_persons.setter
    def max_persons(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def min_component_px(self) -> int:
        ...
    @min_component_px.setter
    def min_component_px(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def no_surface_margin_px(self) -> int:
        ...
    @no_surface_margin_px.setter
    def no_surface_margin_px(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def open_radius_px(self) -> int:
        ...
    @open_radius_px.setter
    def open_radius_px(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def volume_max_m(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        ...
    @volume_max_m.setter
    def volume_max_m(self, arg0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"]) -> None:
        ...
    @property
    def volume_min_m(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        ...
    @volume_min_m.setter
    def volume_min_m(self, arg0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"]) -> None:
        ...
class Person:
    """
    A person found in a frame set.
    """
    def __repr__(self) -> str:
        ...
    @property
    def centroid_m(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        ...
    @property
    def id(self) -> int:
        ...
    @property
    def pixels_per_sensor(self) -> list[int]:
        ...
class Segmentation:
    """
    Per-sensor label images and the persons they label.
    """
    @property
    def labels(self) -> list:
        """
        Per sensor, a read-only (H, W) uint8 view: 0 = background, k = person k, 255 = free space (no reading now nor in the empty scene, away from every person).
        """
    @property
    def persons(self) -> list[Person]:
        ...
class GridSpec:
    """
    A world-aligned voxel grid: origin (corner), size in voxels, voxel size.
    """
    def __init__(self, origin_m: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"], size_vox: typing.Annotated[numpy.typing.ArrayLike, numpy.int32, "[3, 1]"], voxel_size_m: typing.SupportsFloat | typing.SupportsIndex = 0.01) -> None:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def num_voxels(self) -> int:
        ...
    @property
    def origin_m(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        ...
    @property
    def size_vox(self) -> typing.Annotated[numpy.typing.NDArray[numpy.int32], "[3, 1]"]:
        ...
    @property
    def voxel_size_m(self) -> float:
        ...
class CarvePolicy:
    """
    What a sensor says of a voxel it cannot test.
    
    Members:
    
      KEEP
    
      CARVE
    """
    CARVE: typing.ClassVar[CarvePolicy]
    KEEP: typing.ClassVar[CarvePolicy]
    __members__: typing.ClassVar[dict[str, CarvePolicy]]
    @typing.overload
    def __eq__(self, other: CarvePolicy) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: CarvePolicy) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class CarveConfig:
    """
    Carving tolerances and the policies for untestable voxels.
    """
    behind_scene: CarvePolicy
    no_reading: CarvePolicy
    occluded: CarvePolicy
    outside_image: CarvePolicy
    def __init__(self) -> None:
        ...
    def validate(self) -> None:
        ...
    @property
    def behind_scene_min_views(self) -> int:
        ...
    @behind_scene_min_views.setter
    def behind_scene_min_views(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def floor_z_m(self) -> float:
        ...
    @floor_z_m.setter
    def floor_z_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def free_space_tolerance_m(self) -> float:
        ...
    @free_space_tolerance_m.setter
    def free_space_tolerance_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def free_space_tolerance_per_m2(self) -> float:
        ...
    @free_space_tolerance_per_m2.setter
    def free_space_tolerance_per_m2(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_behind_surface_m(self) -> float:
        """
        carve_persons keeps a voxel only where some sensor measures a surface at most this far in front of it (the volume hidden behind every view goes); 0: off.
        """
    @max_behind_surface_m.setter
    def max_behind_surface_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def num_threads(self) -> int:
        ...
    @num_threads.setter
    def num_threads(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class CarveResult:
    """
    The carved grid of one person.
    """
    @property
    def centres_m(self) -> numpy.ndarray:
        """
        World centres (N, 3) float32 of the occupied voxels (new array).
        """
    @property
    def grid(self) -> GridSpec:
        ...
    @property
    def indices(self) -> numpy.ndarray:
        """
        Read-only view (N, 3) int32 of the occupied voxels (ix, iy, iz), in linear order; no copy.
        """
    @property
    def num_occupied(self) -> int:
        ...
    @property
    def occupancy(self) -> numpy.ndarray:
        """
        Read-only view (nx, ny, nz) uint8, 1 = occupied; no copy.
        """
class SensorModelConfig:
    """
    Parameters of the structured-light sensor model (Xtion / Kinect v1 defaults); every effect has an `<effect>_enabled` flag. See cpp/voxmocap/render/sensor_model.h for the models and their sources.
    """
    __hash__: typing.ClassVar[None] = None
    axial_noise_enabled: bool
    edge_holes_enabled: bool
    grazing_enabled: bool
    interference_enabled: bool
    lateral_noise_enabled: bool
    quantisation_enabled: bool
    range_enabled: bool
    shadow_enabled: bool
    @staticmethod
    def all_off() -> SensorModelConfig:
        """
        Every effect off: apply_sensor_model is the identity.
        """
    @staticmethod
    def from_json(text: str) -> SensorModelConfig:
        """
        Missing keys take their defaults; unknown keys and bad values raise ValueError.
        """
    def __eq__(self, arg0: SensorModelConfig) -> bool:
        ...
    def __getstate__(self) -> str:
        ...
    def __init__(self) -> None:
        """
        The defaults: every effect on except interference.
        """
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: str) -> None:
        ...
    def depth_step_m(self, intrinsics: Intrinsics, z_m: typing.SupportsFloat | typing.SupportsIndex) -> float:
        """
        The quantisation step of depth at z_m (m): z^2 / (f b steps).
        """
    def expected_depth_error(self, intrinsics: Intrinsics, z_m: typing.SupportsFloat | typing.SupportsIndex) -> tuple[float, float]:
        """
        (mean_m, sigma_m) of measured minus true depth on a surface at exactly z_m, summed over the quantisation levels: what apply_sensor_model measures on a fronto-parallel plane.
        """
    def predicted_sigma_z_m(self, intrinsics: Intrinsics, z_m: typing.SupportsFloat | typing.SupportsIndex) -> float:
        """
        First-order standard deviation (m) of a measured depth at z_m: sqrt(sigma_d^2 + step^2/12) * z^2 / (f b), with the mm rounding.
        """
    def to_json(self) -> str:
        ...
    def validate(self) -> None:
        """
        Raises ValueError naming the field ('sensor_model.<field>: ...').
        """
    @property
    def baseline_m(self) -> float:
        ...
    @baseline_m.setter
    def baseline_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def edge_hole_probability(self) -> float:
        ...
    @edge_hole_probability.setter
    def edge_hole_probability(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def edge_hole_width_px(self) -> int:
        ...
    @edge_hole_width_px.setter
    def edge_hole_width_px(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def grazing_full_deg(self) -> float:
        ...
    @grazing_full_deg.setter
    def grazing_full_deg(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def grazing_start_deg(self) -> float:
        ...
    @grazing_start_deg.setter
    def grazing_start_deg(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def interference_dropout(self) -> float:
        ...
    @interference_dropout.setter
    def interference_dropout(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def jump_disparity_px(self) -> float:
        ...
    @jump_disparity_px.setter
    def jump_disparity_px(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def lateral_sigma_px(self) -> float:
        ...
    @lateral_sigma_px.setter
    def lateral_sigma_px(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def matching_width_px(self) -> int:
        ...
    @matching_width_px.setter
    def matching_width_px(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def max_range_m(self) -> float:
        ...
    @max_range_m.setter
    def max_range_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def min_range_m(self) -> float:
        ...
    @min_range_m.setter
    def min_range_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def projector_side(self) -> int:
        ...
    @projector_side.setter
    def projector_side(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def shadow_tolerance_px(self) -> float:
        ...
    @shadow_tolerance_px.setter
    def shadow_tolerance_px(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def sigma_disparity_px(self) -> float:
        ...
    @sigma_disparity_px.setter
    def sigma_disparity_px(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def subpixel_steps(self) -> int:
        ...
    @subpixel_steps.setter
    def subpixel_steps(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class TestFamily:
    """
    How a split node tests the feature's bin.
    
    Members:
    
      THRESHOLD : bin < tau goes left (the paper's)
    
      SUBSET : bin in a learned set goes left
    """
    SUBSET: typing.ClassVar[TestFamily]
    THRESHOLD: typing.ClassVar[TestFamily]
    __members__: typing.ClassVar[dict[str, TestFamily]]
    @typing.overload
    def __eq__(self, other: TestFamily) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: TestFamily) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class GridLayout:
    """
    The occupancy copy that fast inference probes.
    
    Members:
    
      BIT_PACKED
    
      PADDED_BYTES
    
      DIRECT
    
      AUTO : bit-packed, whichever kernel runs (the default)
    """
    AUTO: typing.ClassVar[GridLayout]
    BIT_PACKED: typing.ClassVar[GridLayout]
    DIRECT: typing.ClassVar[GridLayout]
    PADDED_BYTES: typing.ClassVar[GridLayout]
    __members__: typing.ClassVar[dict[str, GridLayout]]
    @typing.overload
    def __eq__(self, other: GridLayout) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: GridLayout) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class VectorIsa:
    """
    The instruction set of a vector inference kernel.
    
    Members:
    
      BEST : this CPU's default (vector_kernel_name())
    
      AVX2
    
      AVX512
    """
    AVX2: typing.ClassVar[VectorIsa]
    AVX512: typing.ClassVar[VectorIsa]
    BEST: typing.ClassVar[VectorIsa]
    __members__: typing.ClassVar[dict[str, VectorIsa]]
    @typing.overload
    def __eq__(self, other: VectorIsa) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: VectorIsa) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class ForestTrainConfig:
    """
    Forest training parameters (see voxmocap.forest.ForestConfig).
    """
    test_family: TestFamily
    def __init__(self) -> None:
        ...
    def to_json(self) -> str:
        ...
    def validate(self) -> None:
        ...
    @property
    def level_split_samples(self) -> int:
        ...
    @level_split_samples.setter
    def level_split_samples(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def max_depth(self) -> int:
        ...
    @max_depth.setter
    def max_depth(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def max_split_samples(self) -> int:
        ...
    @max_split_samples.setter
    def max_split_samples(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def min_gain_nats(self) -> float:
        ...
    @min_gain_nats.setter
    def min_gain_nats(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def min_samples_leaf(self) -> int:
        ...
    @min_samples_leaf.setter
    def min_samples_leaf(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def num_candidates(self) -> int:
        ...
    @num_candidates.setter
    def num_candidates(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def num_classes(self) -> int:
        ...
    @num_classes.setter
    def num_classes(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def num_threads(self) -> int:
        ...
    @num_threads.setter
    def num_threads(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def num_trees(self) -> int:
        ...
    @num_trees.setter
    def num_trees(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def position_share(self) -> float:
        ...
    @position_share.setter
    def position_share(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def seed(self) -> int:
        ...
    @seed.setter
    def seed(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def subsample_fraction(self) -> float:
        ...
    @subsample_fraction.setter
    def subsample_fraction(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def voxel_size_m(self) -> float:
        ...
    @voxel_size_m.setter
    def voxel_size_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def window_vox(self) -> int:
        ...
    @window_vox.setter
    def window_vox(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class ForestTrainProgress:
    """
    What training reports after each tree level.
    """
    @property
    def depth(self) -> int:
        ...
    @property
    def elapsed_s(self) -> float:
        ...
    @property
    def fraction(self) -> float:
        ...
    @property
    def level_nodes(self) -> int:
        ...
    @property
    def level_samples(self) -> int:
        ...
    @property
    def message(self) -> str:
        ...
    @property
    def num_trees(self) -> int:
        ...
    @property
    def tree(self) -> int:
        ...
    @property
    def tree_nodes(self) -> int:
        ...
class Forest:
    """
    A trained random forest (voxel feature).
    """
    @staticmethod
    def from_bytes(data: bytes) -> Forest:
        """
        A model from a model file's bytes; ValueError for anything invalid.
        """
    @staticmethod
    def load(path: str) -> Forest:
        """
        RuntimeError if the file cannot be read, ValueError if it is not a valid model.
        """
    def predict(self, occupancy: typing.Any, indices: typing.Any, num_threads: typing.SupportsInt | typing.SupportsIndex = 0, layout: GridLayout = GridLayout.AUTO, vector_kernel: bool = True, vector_isa: VectorIsa = VectorIsa.BEST, reference: bool = False, position_reference: typing.Any = None, num_trees: typing.SupportsInt | typing.SupportsIndex = 0) -> tuple:
        """
        Posteriors (N, num_classes) float32 and argmax labels (N,) uint8 (new arrays) of the voxels `indices` (N, 3) int32 of the grid `occupancy` (nx, ny, nz) uint8 (read in place, not copied). vector_kernel=False runs the scalar kernel where the CPU has a vector one (vector_kernel_available()); vector_isa picks AVX2 or AVX-512 (one the CPU lacks falls back to the best below it); no option changes the result. reference=True runs the plain reference implementation. position_reference: the grid's (ix, iy, iz) that position tests measure from (position_reference(carved)); a model with position tests refuses None. num_trees: the first num_trees trees only, averaged over those (0: every tree).
        """
    def save(self, path: str) -> None:
        ...
    def to_bytes(self) -> bytes:
        """
        The model file's bytes.
        """
    @property
    def feature_kind(self) -> str:
        ...
    @property
    def max_depth(self) -> int:
        ...
    @property
    def num_classes(self) -> int:
        ...
    @property
    def num_leaves(self) -> int:
        ...
    @property
    def num_nodes(self) -> int:
        ...
    @property
    def num_trees(self) -> int:
        ...
    @property
    def part_table_json(self) -> str:
        ...
    @property
    def provenance_json(self) -> str:
        """
        What the data was (JSON object); checked when saved.
        """
    @provenance_json.setter
    def provenance_json(self, arg1: str) -> None:
        ...
    @property
    def training_config_json(self) -> str:
        ...
    @property
    def uses_position(self) -> bool:
        """
        Whether the model has position tests: predict then needs position_reference.
        """
    @property
    def voxel_size_m(self) -> float:
        ...
    @property
    def window_vox(self) -> int:
        ...
class PixelFeatureConfig:
    """
    The depth-pixel feature's training parameters (see voxmocap.baseline).
    """
    def __init__(self) -> None:
        ...
    def to_json(self) -> str:
        ...
    def validate(self) -> None:
        ...
    @property
    def background_m(self) -> float:
        ...
    @background_m.setter
    def background_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_offset_px_m(self) -> float:
        ...
    @max_offset_px_m.setter
    def max_offset_px_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_threshold_scale_m(self) -> float:
        ...
    @max_threshold_scale_m.setter
    def max_threshold_scale_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def min_threshold_scale_m(self) -> float:
        ...
    @min_threshold_scale_m.setter
    def min_threshold_scale_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def unary_probability(self) -> float:
        ...
    @unary_probability.setter
    def unary_probability(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class PixelForest:
    """
    A trained random forest (depth-pixel feature).
    """
    @staticmethod
    def from_bytes(data: bytes) -> PixelForest:
        """
        A model from a model file's bytes; ValueError for anything invalid or of another kind.
        """
    @staticmethod
    def load(path: str) -> PixelForest:
        """
        RuntimeError if the file cannot be read, ValueError if it is not a valid pixel model.
        """
    def predict(self, depth_mm: typing.Any, mask: typing.Any, pixels: typing.Any, num_threads: typing.SupportsInt | typing.SupportsIndex = 0, reference: bool = False) -> tuple:
        """
        Posteriors (N, num_classes) float32 and argmax labels (N,) uint8 (new arrays) of the foreground pixels (N, 2) int32 (col, row) of depth_mm (H, W) uint16 with mask (H, W) uint8 (non-zero = the person), read in place. reference=True runs the plain reference implementation.
        """
    def save(self, path: str) -> None:
        ...
    def to_bytes(self) -> bytes:
        """
        The model file's bytes.
        """
    @property
    def background_m(self) -> float:
        ...
    @property
    def feature_kind(self) -> str:
        ...
    @property
    def max_depth(self) -> int:
        ...
    @property
    def max_offset_px_m(self) -> float:
        ...
    @property
    def num_classes(self) -> int:
        ...
    @property
    def num_leaves(self) -> int:
        ...
    @property
    def num_nodes(self) -> int:
        ...
    @property
    def num_trees(self) -> int:
        ...
    @property
    def part_table_json(self) -> str:
        ...
    @property
    def provenance_json(self) -> str:
        """
        What the data was, and the baseline's joint offsets (JSON object); checked when saved.
        """
    @provenance_json.setter
    def provenance_json(self, arg1: str) -> None:
        ...
    @property
    def training_config_json(self) -> str:
        ...
class MeanShiftConfig:
    """
    The shrinking-window mean shift of the joints.
    """
    def __init__(self) -> None:
        ...
    def validate(self) -> None:
        ...
    @property
    def coarse_cell_m(self) -> float:
        """
        windows at least coarse_min_radius_m wide shift over cells pooled into cubes of this (0: never)
        """
    @coarse_cell_m.setter
    def coarse_cell_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def coarse_min_radius_m(self) -> float:
        ...
    @coarse_min_radius_m.setter
    def coarse_min_radius_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_iterations(self) -> int:
        ...
    @max_iterations.setter
    def max_iterations(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def min_density_ratio(self) -> float:
        ...
    @min_density_ratio.setter
    def min_density_ratio(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def min_support(self) -> float:
        ...
    @min_support.setter
    def min_support(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def min_weight(self) -> float:
        ...
    @min_weight.setter
    def min_weight(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def shrink(self) -> float:
        ...
    @shrink.setter
    def shrink(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def start_radius_m(self) -> float:
        ...
    @start_radius_m.setter
    def start_radius_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def target_radius_m(self) -> float:
        ...
    @target_radius_m.setter
    def target_radius_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tolerance_m(self) -> float:
        ...
    @tolerance_m.setter
    def tolerance_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class LimbRepairConfig:
    """
    The repairs of limb joints after mean shift: knees and feet put on one limb, arm joints out of reach of the joint above, wrists drawn to their elbows (joints/limb_repair.h).
    """
    enabled: bool
    feet_follow_knees: bool
    def __init__(self) -> None:
        ...
    def validate(self) -> None:
        ...
    @property
    def elbow_reach_m(self) -> float:
        """
        an elbow is sought among its cells within this of its shoulder (0: off)
        """
    @elbow_reach_m.setter
    def elbow_reach_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def forearm_end_min_weight(self) -> float:
        """
        the forearm's end is sought among cells of at least this wrist weight
        """
    @forearm_end_min_weight.setter
    def forearm_end_min_weight(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def forearm_end_quantile(self) -> float:
        """
        ... as far from the elbow as this quantile of their distances (by voxels)
        """
    @forearm_end_quantile.setter
    def forearm_end_quantile(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def min_forearm_m(self) -> float:
        """
        a wrist closer than this to its elbow is moved to the forearm's far end (0: off)
        """
    @min_forearm_m.setter
    def min_forearm_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def min_second_share(self) -> float:
        ...
    @min_second_share.setter
    def min_second_share(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def min_separation_m(self) -> float:
        ...
    @min_separation_m.setter
    def min_separation_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def suppression_radius_m(self) -> float:
        ...
    @suppression_radius_m.setter
    def suppression_radius_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def wrist_reach_m(self) -> float:
        """
        a wrist is sought among its cells within this of its elbow (0: off)
        """
    @wrist_reach_m.setter
    def wrist_reach_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class LegContinuityConfig:
    """
    Legs traded back to follow the frame set before (joints/leg_continuity.h).
    """
    def __init__(self) -> None:
        ...
    def validate(self) -> None:
        ...
    @property
    def match_radius_m(self) -> float:
        """
        a person's earlier skeleton: the one whose hips' midpoint lies nearest, within this
        """
    @match_radius_m.setter
    def match_radius_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def swap_ratio(self) -> float:
        """
        traded when the traded knees and feet lie under this share of the labelled ones' distance from the earlier ones (0: never)
        """
    @swap_ratio.setter
    def swap_ratio(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class PipelineConfig:
    """
    Everything the one-call pipeline runs with, but the model.
    """
    carve: CarveConfig
    limb_repair: LimbRepairConfig
    mean_shift: MeanShiftConfig
    refine_heading: bool
    segment: SegmentConfig
    def __init__(self) -> None:
        ...
    def validate(self) -> None:
        ...
    @property
    def canonical_heading(self) -> bool:
        """
        Turn each person to its canonical heading before the forest (as the model was trained).
        """
    @canonical_heading.setter
    def canonical_heading(self, arg0: bool) -> None:
        ...
    @property
    def classify_block_vox(self) -> typing.Annotated[list[int], "FixedSize(3)"]:
        """
        (x, y, z) voxels of a block of which the forest classifies one (group_into_blocks); (1, 1, 1): every voxel.
        """
    @classify_block_vox.setter
    def classify_block_vox(self, arg0: typing.Annotated[collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex], "FixedSize(3)"]) -> None:
        ...
    @property
    def confidence_calibration(self) -> dict:
        """
        {joint name: (confidences, probabilities)}: the knots each joint's confidence is mapped through (tracking/confidence_calibration.py); {} leaves mean shift's share as it is.
        """
    @confidence_calibration.setter
    def confidence_calibration(self, arg1: dict) -> None:
        ...
    @property
    def heading_axes(self) -> int:
        """
        Deciding afresh: how many axes, spread over a half turn from the shoulder band's, the forest scores (each with both half turns) before the refinement; 1: the band's axis alone.
        """
    @heading_axes.setter
    def heading_axes(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def heading_axes_followed(self) -> int:
        """
        Following an earlier heading: how many axes the forest scores, the earlier heading's (both half turns) and the others spread over a half turn from it (each on its half turn nearer the earlier heading); 1: the earlier axis alone.
        """
    @heading_axes_followed.setter
    def heading_axes_followed(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def heading_axes_sample_every(self) -> int:
        """
        With heading_axes > 1: each axis candidate is scored on every n-th voxel.
        """
    @heading_axes_sample_every.setter
    def heading_axes_sample_every(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def heading_axis_from_earlier(self) -> bool:
        """
        With earlier headings: the first axis scored is the earlier heading's, not the shoulder band's.
        """
    @heading_axis_from_earlier.setter
    def heading_axis_from_earlier(self, arg0: bool) -> None:
        ...
    @property
    def heading_evidence_keep(self) -> float:
        """
        With earlier headings: the share of a person's earlier evidence for its half turn that the next frame set adds to its own (0: each frame set's half turn is its own).
        """
    @heading_evidence_keep.setter
    def heading_evidence_keep(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def heading_follow_radius_m(self) -> float:
        """
        How near (pivot to pivot, horizontal metres) an earlier heading must be to be the person's.
        """
    @heading_follow_radius_m.setter
    def heading_follow_radius_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def heading_sign(self) -> str:
        """
        How the half turn of the shoulder axis is decided: 'feet' or 'forest' (see heading.py).
        """
    @heading_sign.setter
    def heading_sign(self, arg1: str) -> None:
        ...
    @property
    def heading_switch_margin(self) -> float:
        """
        Following an earlier heading: how much higher (sign score) another axis must score than the earlier axis to be taken instead.
        """
    @heading_switch_margin.setter
    def heading_switch_margin(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def heading_switch_margin_per_deg(self) -> float:
        """
        Following an earlier heading: the margin added a degree beyond 45 that another axis's turn lies from the earlier heading.
        """
    @heading_switch_margin_per_deg.setter
    def heading_switch_margin_per_deg(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def heading_trees(self) -> int:
        ...
    @heading_trees.setter
    def heading_trees(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def joint_child_pull_m(self) -> numpy.ndarray:
        """
        (13, 3, 3) float64: each mode's pull towards its child joint (a matrix times the unit direction, in metres; joint_corrections.py).
        """
    @joint_child_pull_m.setter
    def joint_child_pull_m(self, arg1: typing.Any) -> None:
        ...
    @property
    def joint_pull_m(self) -> numpy.ndarray:
        """
        (13, 3, 3) float64: each mode's pull towards its parent joint (a matrix times the unit direction, in metres; joint_corrections.py).
        """
    @joint_pull_m.setter
    def joint_pull_m(self, arg1: typing.Any) -> None:
        ...
    @property
    def joints_from_blocks(self) -> bool:
        """
        With blocks, mean shift runs on them too (block_cells: a cell a block, weighing its voxels) instead of on every voxel.
        """
    @joints_from_blocks.setter
    def joints_from_blocks(self, arg0: bool) -> None:
        ...
    @property
    def keep_voxels(self) -> bool:
        """
        Keep each person's grid and full posteriors (diagnostics).
        """
    @keep_voxels.setter
    def keep_voxels(self, arg0: bool) -> None:
        ...
    @property
    def leg_continuity(self) -> LegContinuityConfig:
        """
        Legs traded back to follow the frame set before: applied by live capture and by SkeletonTracker.process given the frame set before, not by process itself.
        """
    @leg_continuity.setter
    def leg_continuity(self, arg0: LegContinuityConfig) -> None:
        ...
    @property
    def min_joint_views(self) -> int:
        """
        A joint placed where fewer sensors than this, or than all but one of the rig's, have it in view is not found; 0: off.
        """
    @min_joint_views.setter
    def min_joint_views(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def min_person_voxels(self) -> int:
        """
        A person carved to fewer voxels is not reported (no skeleton, no heading to follow).
        """
    @min_person_voxels.setter
    def min_person_voxels(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def num_threads(self) -> int:
        """
        The forest's threads; 0 = every core.
        """
    @num_threads.setter
    def num_threads(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def padding_m(self) -> float:
        ...
    @padding_m.setter
    def padding_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def refine_heading_passes(self) -> int:
        ...
    @refine_heading_passes.setter
    def refine_heading_passes(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def refine_heading_stop_deg(self) -> float:
        ...
    @refine_heading_stop_deg.setter
    def refine_heading_stop_deg(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def sign_sample_every(self) -> int:
        ...
    @sign_sample_every.setter
    def sign_sample_every(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def turned_joint_constant_m(self) -> numpy.ndarray:
        """
        (13, 3) float64: each mode's constant correction in the turned frame (joint_corrections.py).
        """
    @turned_joint_constant_m.setter
    def turned_joint_constant_m(self, arg1: typing.Any) -> None:
        ...
    @property
    def voxel_size_m(self) -> float:
        ...
    @voxel_size_m.setter
    def voxel_size_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class PersonSkeleton:
    """
    One person's skeleton from the pipeline.
    """
    @property
    def carved(self) -> typing.Any:
        """
        The grid the forest saw (keep_voxels only, else None); a view into this skeleton.
        """
    @property
    def confidence(self) -> numpy.ndarray:
        ...
    @property
    def found(self) -> typing.Any:
        ...
    @property
    def heading_evidence(self) -> float:
        """
        How much surer (sign score) the forest was of this half turn than of the other, with the earlier frame sets' evidence it followed.
        """
    @property
    def joints_m(self) -> numpy.ndarray:
        """
        (13, 3) world metres, NaN where missing (new array).
        """
    @property
    def num_voxels(self) -> int:
        ...
    @property
    def person_id(self) -> int:
        ...
    @property
    def pivot_m(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    @property
    def posteriors(self) -> typing.Any:
        """
        Read-only view (N, NUM_PARTS) float32 of the carved voxels' posteriors (keep_voxels only, else None).
        """
    @property
    def support(self) -> numpy.ndarray:
        ...
    @property
    def yaw_rad(self) -> float:
        ...
class PipelineResult:
    """
    One frame set's skeletons and stage timings.
    """
    def headings(self) -> list:
        """
        Each person's heading and the evidence for its half turn, (yaw_rad, pivot_m, evidence): what SkeletonPipeline.process takes as `earlier` next.
        """
    @property
    def skeletons(self) -> list:
        """
        The people's skeletons, in the segmentation's order (views into this result, not copies).
        """
    @property
    def timings_ms(self) -> dict:
        """
        Milliseconds of segment, carve, turn, classify, joints (summed over people) and total.
        """
class SkeletonPipeline:
    """
    Frame set to skeletons in one call: segment, carve, turn, classify, joints.
    """
    def __init__(self, rig: Rig, backgrounds: list, model: bytes, config: PipelineConfig = ...) -> None:
        """
        backgrounds: a (H, W) uint16 array a sensor (copied); model: the model file's bytes (ForestModel.to_bytes()). ValueError for any mismatch (sizes, voxel size, part count).
        """
    def process(self, depths: list, earlier: typing.Any = None) -> PipelineResult:
        """
        Skeletons of one frame set: a (H, W) uint16 depth image a sensor, in rig order (views, not copied). earlier: the people's headings in the frame set before, (yaw_rad, pivot_m, evidence) each (PipelineResult.headings), which the half turns follow (PipelineConfig.heading_evidence_keep); None decides each frame set afresh. ValueError for a heading that is not finite. The GIL is released while it runs.
        """
    @property
    def config(self) -> PipelineConfig:
        ...
class BallDetectorConfig:
    """
    Finding the calibration ball in a depth image.
    """
    def __init__(self) -> None:
        ...
    def validate(self) -> None:
        ...
    @property
    def margin_m(self) -> float:
        ...
    @margin_m.setter
    def margin_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def margin_per_m2(self) -> float:
        ...
    @margin_per_m2.setter
    def margin_per_m2(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_sample_points(self) -> int:
        ...
    @max_sample_points.setter
    def max_sample_points(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def min_inlier_fraction(self) -> float:
        ...
    @min_inlier_fraction.setter
    def min_inlier_fraction(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def min_inliers(self) -> int:
        ...
    @min_inliers.setter
    def min_inliers(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def min_pixels(self) -> int:
        ...
    @min_pixels.setter
    def min_pixels(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def radius_m(self) -> float:
        ...
    @radius_m.setter
    def radius_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def radius_tolerance(self) -> float:
        ...
    @radius_tolerance.setter
    def radius_tolerance(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def ransac_iterations(self) -> int:
        ...
    @ransac_iterations.setter
    def ransac_iterations(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def refine_iterations(self) -> int:
        ...
    @refine_iterations.setter
    def refine_iterations(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def threshold_m(self) -> float:
        ...
    @threshold_m.setter
    def threshold_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def threshold_per_m2(self) -> float:
        ...
    @threshold_per_m2.setter
    def threshold_per_m2(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tukey_sigmas(self) -> float:
        ...
    @tukey_sigmas.setter
    def tukey_sigmas(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class TrackRegistrationConfig:
    """
    Registering the sensors from ball tracks.
    """
    estimate_time_offsets: bool
    def __init__(self) -> None:
        ...
    def validate(self) -> None:
        ...
    @property
    def acceleration_sigma_mps2(self) -> float:
        ...
    @acceleration_sigma_mps2.setter
    def acceleration_sigma_mps2(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def frame_period_us(self) -> float:
        ...
    @frame_period_us.setter
    def frame_period_us(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def iterations(self) -> int:
        ...
    @iterations.setter
    def iterations(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def max_time_offset_us(self) -> float:
        ...
    @max_time_offset_us.setter
    def max_time_offset_us(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def min_common(self) -> int:
        ...
    @min_common.setter
    def min_common(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def min_outlier_m(self) -> float:
        ...
    @min_outlier_m.setter
    def min_outlier_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def outlier_rounds(self) -> int:
        ...
    @outlier_rounds.setter
    def outlier_rounds(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def outlier_sigmas(self) -> float:
        ...
    @outlier_sigmas.setter
    def outlier_sigmas(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def reference(self) -> int:
        ...
    @reference.setter
    def reference(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def sigma_m(self) -> float:
        ...
    @sigma_m.setter
    def sigma_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def sigma_per_m2(self) -> float:
        ...
    @sigma_per_m2.setter
    def sigma_per_m2(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class SensorRegistration:
    """
    One sensor's pose and clock against the reference.
    """
    @property
    def median_m(self) -> float:
        ...
    @property
    def num_observations(self) -> int:
        ...
    @property
    def num_used(self) -> int:
        ...
    @property
    def reference_from_camera(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 4]"]:
        ...
    @property
    def residual_m(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def rms_m(self) -> float:
        ...
    @property
    def time_offset_us(self) -> float:
        ...
    @property
    def used(self) -> typing.Any:
        ...
class TrackRegistration:
    """
    Every sensor's registration and the fused track.
    """
    @property
    def iterations(self) -> int:
        ...
    @property
    def outlier_rounds(self) -> int:
        ...
    @property
    def sensors(self) -> list[SensorRegistration]:
        ...
    @property
    def track_m(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def track_times_us(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
class FloorConfig:
    """
    Fitting the floor plane of the empty scene.
    """
    def __init__(self) -> None:
        ...
    def validate(self) -> None:
        ...
    @property
    def max_tilt_deg(self) -> float:
        ...
    @max_tilt_deg.setter
    def max_tilt_deg(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def min_inliers(self) -> int:
        ...
    @min_inliers.setter
    def min_inliers(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def pixel_stride(self) -> int:
        ...
    @pixel_stride.setter
    def pixel_stride(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def ransac_iterations(self) -> int:
        ...
    @ransac_iterations.setter
    def ransac_iterations(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def threshold_m(self) -> float:
        ...
    @threshold_m.setter
    def threshold_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def threshold_per_m2(self) -> float:
        ...
    @threshold_per_m2.setter
    def threshold_per_m2(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class FloorPlane:
    """
    A plane normal . p + offset_m = 0, normal towards up.
    """
    def __init__(self) -> None:
        ...
    @property
    def normal(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        ...
    @normal.setter
    def normal(self, arg0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"]) -> None:
        ...
    @property
    def num_inliers(self) -> int:
        ...
    @property
    def offset_m(self) -> float:
        ...
    @offset_m.setter
    def offset_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def rms_m(self) -> float:
        ...
class SyncConfig:
    """
    How frames are grouped into frame sets by time (synchroniser.h). Setting an attribute validates it (ValueError naming the field).
    """
    def __init__(self, *, tolerance_us: typing.SupportsInt | typing.SupportsIndex = 0, max_wait_us: typing.SupportsInt | typing.SupportsIndex = 0, frame_rate_hz: typing.SupportsFloat | typing.SupportsIndex = 30.0) -> None:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def frame_rate_hz(self) -> float:
        """
        The frame period the defaults derive from.
        """
    @frame_rate_hz.setter
    def frame_rate_hz(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_wait_us(self) -> int:
        """
        How long a set waits for a live sensor with nothing queued; 0 = two frame periods.
        """
    @max_wait_us.setter
    def max_wait_us(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def tolerance_us(self) -> int:
        """
        Frames within this of a set's earliest one belong to it; 0 = half a frame period.
        """
    @tolerance_us.setter
    def tolerance_us(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class SourceOptions:
    """
    What every opener of a CaptureSource takes (source.h). Setting an attribute validates it (ValueError naming the field).
    """
    def __init__(self, *, queue_capacity: typing.SupportsInt | typing.SupportsIndex = 8, drop_oldest: bool = True, lost_timeout_ms: typing.SupportsInt | typing.SupportsIndex = 1000, reconnect: bool = True, reconnect_interval_ms: typing.SupportsInt | typing.SupportsIndex = 250, playback_speed: typing.SupportsFloat | typing.SupportsIndex = -1.0, paused: bool = False, sync: SyncConfig | None = None) -> None:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def drop_oldest(self) -> bool:
        """
        A full queue drops its oldest frame; else the reader waits for room.
        """
    @drop_oldest.setter
    def drop_oldest(self, arg1: bool) -> None:
        ...
    @property
    def lost_timeout_ms(self) -> int:
        """
        A live sensor that delivers nothing this long is lost.
        """
    @lost_timeout_ms.setter
    def lost_timeout_ms(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def paused(self) -> bool:
        """
        The readers wait for CaptureSource.start() or the first next(), so that a recording started meanwhile gets the first frame.
        """
    @paused.setter
    def paused(self, arg1: bool) -> None:
        ...
    @property
    def playback_speed(self) -> float:
        """
        Files and simulated devices: -1 one frame per read, 0 fastest, > 0 real time times this, NaN leaves the device's own.
        """
    @playback_speed.setter
    def playback_speed(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def queue_capacity(self) -> int:
        """
        Frames a sensor, waiting to be grouped.
        """
    @queue_capacity.setter
    def queue_capacity(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def reconnect(self) -> bool:
        """
        Reopen a lost device in the background.
        """
    @reconnect.setter
    def reconnect(self, arg1: bool) -> None:
        ...
    @property
    def reconnect_interval_ms(self) -> int:
        """
        Time between reconnection attempts.
        """
    @reconnect_interval_ms.setter
    def reconnect_interval_ms(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def sync(self) -> SyncConfig:
        """
        The synchroniser's settings (SyncConfig).
        """
    @sync.setter
    def sync(self, arg1: SyncConfig) -> None:
        ...
class CaptureDevice:
    """
    A device OpenNI2 sees.
    """
    def __repr__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def serial(self) -> str:
        ...
    @property
    def uri(self) -> str:
        ...
    @property
    def usb_product_id(self) -> int:
        ...
    @property
    def usb_vendor_id(self) -> int:
        ...
    @property
    def vendor(self) -> str:
        ...
class FrameSet:
    """
    Synchronised frames: per rig sensor a (H, W) uint16 depth array (mm, owned by the set, no copy) or None where the sensor is absent.
    """
    @property
    def complete(self) -> bool:
        ...
    @property
    def depth(self) -> list:
        ...
    @property
    def device_timestamps_us(self) -> list:
        ...
    @property
    def frame_indices(self) -> list:
        ...
    @property
    def index(self) -> int:
        ...
    @property
    def present(self) -> list[bool]:
        ...
    @property
    def spread_us(self) -> int:
        """
        Latest minus earliest member time.
        """
    @property
    def timestamp_us(self) -> int:
        """
        The earliest member's time (rig clock).
        """
    @property
    def timestamps_us(self) -> list:
        """
        Per sensor: device time + time_offset_us.
        """
class CaptureRecording:
    """
    An .oni recording in progress (see CaptureSource.record).
    """
    def stop(self) -> dict:
        """
        Closes every .oni file and completes recording.json; returns what it holds.
        """
class CaptureSource:
    """
    Synchronised frame sets from devices, a recording or a dataset folder.
    """
    def __enter__(self) -> CaptureSource:
        ...
    def __exit__(self, *args) -> None:
        ...
    def __iter__(self) -> CaptureSource:
        ...
    def __next__(self) -> FrameSet:
        ...
    def bindings(self) -> list:
        """
        Which device or file feeds each rig sensor.
        """
    def close(self) -> None:
        ...
    def counters(self) -> list:
        """
        Per sensor: what came in and what became of it (frames.h).
        """
    def events(self) -> list:
        """
        Losses, recoveries, reconnections, ends and errors, with their times.
        """
    def next(self, timeout_ms: typing.SupportsInt | typing.SupportsIndex = -1) -> typing.Any:
        """
        The next FrameSet, or None on timeout or at the end (see finished). The GIL is released while waiting.
        """
    def record(self, folder: str) -> CaptureRecording:
        """
        Starts recording every sensor into folder/<sensor>.oni with rig.json and recording.json (devices only): from the next frame each device sends, or on a source opened paused and not yet started, from its first.
        """
    def start(self) -> None:
        """
        Starts the readers of a source opened with options.paused (next() does too).
        """
    def states(self) -> list[str]:
        ...
    @property
    def cpu_seconds(self) -> float:
        """
        CPU time of this layer so far (readers and the consumer inside next).
        """
    @property
    def description(self) -> str:
        ...
    @property
    def finished(self) -> bool:
        ...
    @property
    def rig(self) -> Rig:
        ...
    @property
    def started(self) -> bool:
        ...
def apply_sensor_model(intrinsics: Intrinsics, depth_mm: typing.Any, config: SensorModelConfig, seed: typing.SupportsInt | typing.SupportsIndex, overlap_mask: typing.Any = None) -> numpy.ndarray:
    """
    What a structured-light sensor delivers for a clean depth image: (H, W) uint16 mm (0 = nothing) -> a new (H, W) uint16 array. Deterministic for a seed (use one per sensor and frame). overlap_mask (H, W) uint8, nonzero = also lit by another sensor, is needed when config.interference_enabled.
    """
def apply_sensor_model_rig(rig: Rig, depths: list, config: SensorModelConfig, seeds: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex]) -> list:
    """
    apply_sensor_model for every sensor, one sensor a core; seeds[s] for sensor s. New arrays.
    """
def back_project(sensor: Sensor, depth_mm: typing.Any, labels: typing.Any = None, label: typing.SupportsInt | typing.SupportsIndex = 0) -> numpy.ndarray:
    """
    World points (N, 3) float32 of the valid pixels (only those whose label equals `label` when labels are given), row-major order. New array.
    """
def block_cells(carved: CarveResult, block_of: typing.Any) -> tuple[numpy.ndarray, numpy.ndarray]:
    """
    The blocks of group_into_blocks (its block_of) as mean shift's cells, as the pipeline makes them (joints_from_blocks): (centres_m (M, 3) float32, the centroid of each block's voxels' centres; voxels (M,) float32, how many it holds), in the order of its representatives. ValueError for a block index below 0.
    """
def body_tables_json() -> str:
    """
    The joint and body-part tables as JSON.
    """
def carve(rig: Rig, depths: list, labels: list, person: typing.SupportsInt | typing.SupportsIndex, grid: GridSpec, config: CarveConfig = ..., reference: bool = False) -> CarveResult:
    """
    Carves `grid` for label `person` from per-sensor (H, W) uint16 depths and uint8 labels (views, not copied). reference=True runs the slow reference carver.
    """
def carve_persons(rig: Rig, depths: list, labels: list, num_persons: typing.SupportsInt | typing.SupportsIndex, voxel_size_m: typing.SupportsFloat | typing.SupportsIndex = 0.01, padding_m: typing.SupportsFloat | typing.SupportsIndex = 0.0, config: CarveConfig = ...) -> list[CarveResult]:
    """
    One grid per person 1..num_persons, around its fused points, carved.
    """
def detect_balls(intrinsics: Intrinsics, depths: typing.Any, background: typing.Any, config: BallDetectorConfig = ...) -> dict:
    """
    The ball in each of depths (N, H, W) uint16 against background (H, W) uint16, frames on the cores. Returns a dict of new arrays: found (N,) bool, centre_m (N, 3) camera frame, num_points, num_inliers (N,) int32, rms_m, fitted_radius_m (N,) float64.
    """
def estimate_heading(carved: CarveResult) -> tuple[float, typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]]:
    """
    (yaw_rad, pivot_m (2,)): the principal horizontal axis of the shoulder band (mod pi).
    """
def estimate_joints(points_m: typing.Any, posteriors: typing.Any, config: MeanShiftConfig = ..., limb_repair: LimbRepairConfig | None = None, cell_voxels: typing.Any = None) -> dict:
    """
    The 13 joints from cells (N, 3) float32 with part posteriors (N, NUM_PARTS) float32: a dict of positions_m (13, 3) (NaN = missing), found, support and confidence (13,). An empty cell set gives no joints and no error. With limb_repair (a LimbRepairConfig), knees, feet, elbows and wrists are then repaired as the one-call pipeline does. cell_voxels (N,) float32: the voxels each cell stands for (block_cells), its weight the posteriors' times that; None: one voxel a cell.
    """
def fit_floor_plane(depths: list, intrinsics: collections.abc.Sequence[Intrinsics], frame_from_camera: collections.abc.Sequence[typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[4, 4]"]], up_hint: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"], config: FloorConfig = ...) -> FloorPlane:
    """
    The floor plane (in the common frame) from every sensor's empty-scene depth (H, W) uint16, mapped by frame_from_camera (4x4 each); only planes facing up_hint are candidates.
    """
def fit_sphere_fixed_radius(points: typing.Any, start: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"], radius_m: typing.SupportsFloat | typing.SupportsIndex, threshold_m: typing.SupportsFloat | typing.SupportsIndex) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"], float, int]:
    """
    Least-squares sphere of a known radius through points (N, 3): (centre, rms_m, num_inliers).
    """
def follow_earlier_legs(earlier: list, now: list, config: LegContinuityConfig = ...) -> list[bool]:
    """
    Which of the skeletons `now` (a list of (13, 3) joint positions, NaN where not found) are to have their knees and feet traded to follow the frame set before (`earlier`, the same), as live capture trades them. A list of bools; the arrays are not changed.
    """
def follows_earlier(previous_us: typing.Any, timestamp_us: typing.SupportsInt | typing.SupportsIndex) -> bool:
    """
    Whether a frame set at timestamp_us follows the headings of one processed at previous_us (None: none yet): only when at most FOLLOW_MAX_GAP_US after it. Live capture's rule, for the offline paths.
    """
def forest_body_scene(seed: typing.SupportsInt | typing.SupportsIndex) -> tuple:
    """
    A solid body-like stand-in: (occupancy, indices, labels) with 11 limb-segment labels.
    """
def forest_box_scene(seed: typing.SupportsInt | typing.SupportsIndex) -> tuple:
    """
    The known-answer scene: (occupancy, indices, labels); labels 1 top, 2 bottom, 3 low-x face, 4 inside.
    """
def grid_around_points(points: typing.Any, voxel_size_m: typing.SupportsFloat | typing.SupportsIndex = 0.01, padding_m: typing.SupportsFloat | typing.SupportsIndex = 0.05) -> GridSpec:
    """
    The lattice-aligned grid covering world points (N, 3) float32 plus padding.
    """
def group_into_blocks(carved: CarveResult, block_vox: typing.Annotated[collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex], "FixedSize(3)"]) -> tuple[numpy.ndarray, numpy.ndarray]:
    """
    The blocks the pipeline classifies a carving by (pipeline/voxel_blocks.h): (representatives (M, 3) int32, block_of (N,) int32), the one voxel of each block the forest classifies and, for each occupied voxel, its block's row. ValueError for a side outside [1, 8].
    """
def half_turn(turned: CarveResult, pivot_m: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"]) -> CarveResult:
    """
    A carving turned about pivot (on the half-voxel lattice) turned half a circle more about it, by mirroring its columns: turn_to_heading with yaw + pi, without resampling.
    """
def inspect_oni_file(path: str) -> dict:
    """
    Walks an .oni file's records: sound or not, whole frames, where it breaks off.
    """
def list_capture_devices() -> list[CaptureDevice]:
    """
    Every device OpenNI2 sees (its drivers loaded from OpenNI2's driver folder), in enumeration order. RuntimeError when OpenNI2 cannot start.
    """
def mean_shift_mode(points_m: typing.Any, weights: typing.Any, config: MeanShiftConfig = ..., reference: bool = False) -> dict:
    """
    The mode of weighted points (N, 3) float32 with weights (N,) float32, as a dict.
    """
def open_dataset_source(folder: str, sequence: str = '', options: SourceOptions | None = None) -> CaptureSource:
    """
    Plays a dataset folder's sequence ('' = the first) through the same synchroniser; nothing is dropped. options: SourceOptions (None: the defaults).
    """
def open_devices(rig: Rig, options: SourceOptions | None = None) -> CaptureSource:
    """
    Opens the OpenNI2 devices of a rig: a sensor's `device` (serial or URI) picks its device, the others take the rest in enumeration order (printed). ValueError naming a device no one has; RuntimeError for device failures. options: SourceOptions (None: the defaults).
    """
def open_oni_files(rig: Rig, paths: collections.abc.Sequence[str], options: SourceOptions | None = None) -> CaptureSource:
    """
    Plays one .oni file a rig sensor through OpenNI2's file player (checked first: RuntimeError names a truncated or damaged file). options: SourceOptions (None: the defaults).
    """
def open_recording(folder: str, options: SourceOptions | None = None) -> CaptureSource:
    """
    Plays a recording folder (recording.json, rig.json, one .oni a sensor); its frame rate overrides options.sync.frame_rate_hz. options: SourceOptions (None: the defaults).
    """
def overlap_mask(rig: Rig, index: typing.SupportsInt | typing.SupportsIndex, depths: list, tolerance_m: typing.SupportsFloat | typing.SupportsIndex = 0.05) -> numpy.ndarray:
    """
    (H, W) uint8 mask of sensor `index`: 1 where its surface is also seen (and so lit) by another sensor of the rig, from one clean depth image per sensor. For apply_sensor_model's overlap_mask.
    """
def pipeline_config_of_model(model: bytes, base: PipelineConfig = ...) -> PipelineConfig:
    """
    The settings a model file carries (pipeline/model_settings.h): its voxel size, heading rule, mean shift, limb repairs and joint corrections, on top of `base` (segmentation, carving, threads). model: the file's bytes. ValueError naming the provenance key for a malformed entry.
    """
def pivot_on_half_voxels(pivot_m: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"], voxel_size_m: typing.SupportsFloat | typing.SupportsIndex) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
    """
    The pivot (2,) moved to the nearest multiple of half a voxel in x and y: about it, half_turn is exact.
    """
def pixel_features(depth_mm: typing.Any, mask: typing.Any, pixels: typing.Any, offsets: typing.Any, background_m: typing.SupportsFloat | typing.SupportsIndex = 10.0) -> numpy.ndarray:
    """
    The depth-pixel feature: values (N, K) float32 (metres, a new array) at the foreground pixels (N, 2) int32 (col, row) for K offset pairs (K, 4) float32 (ux, uy, vx, vy in pixel metres).
    """
def position_reference(carved: CarveResult) -> typing.Annotated[numpy.typing.NDArray[numpy.int32], "[3, 1]"]:
    """
    (ix, iy, iz) int: the voxel that the forest's position tests measure from: the occupied voxels' centroid across, the floor (world z = 0) up.
    """
def propagate_labels(carved: CarveResult, joints_m: typing.Any, max_seed_distance_m: typing.SupportsFloat | typing.SupportsIndex = 0.06) -> tuple[numpy.ndarray, numpy.ndarray, list[int]]:
    """
    Propagative part labels of a carved person from its 13 joints ((13, 3) float64 world metres, NaN = missing): (parts (N,) uint8 in indices order, 0 = unreached; geodesic distance (N,) float32; seed voxels per part). New arrays.
    """
def read_png16(path: str, width: typing.SupportsInt | typing.SupportsIndex = 0, height: typing.SupportsInt | typing.SupportsIndex = 0) -> numpy.ndarray:
    """
    Reads a 16-bit single-channel PNG into a new (H, W) uint16 array. width, height: the size required (0: any); the header is checked before decoding (ValueError naming the file).
    """
def read_png8(path: str, width: typing.SupportsInt | typing.SupportsIndex = 0, height: typing.SupportsInt | typing.SupportsIndex = 0) -> numpy.ndarray:
    """
    Reads an 8-bit single-channel PNG into a new (H, W) uint8 array. width, height: the size required (0: any); the header is checked before decoding (ValueError naming the file).
    """
def register_tracks(tracks: list, config: TrackRegistrationConfig = ...) -> TrackRegistration:
    """
    Registers [(name, timestamps_us (N,) int64, centres_m (N, 3) float64 camera frame)] to the reference sensor (config.reference): poses, time offsets, residuals, the fused track.
    """
def render_meshes(sensor: Sensor, meshes: list, background_depth_mm: typing.Any = None, background_ids: typing.Any = None, max_range_m: typing.SupportsFloat | typing.SupportsIndex = 10.0) -> tuple:
    """
    Z-buffer render of meshes [(vertices_m (V, 3) float32, faces (F, 3) int32, face_parts (F,) uint8 or None, object_id)] over an optional static background. Returns new arrays (depth_mm uint16, parts uint8, object_ids uint8), each (H, W).
    """
def render_meshes_rig(rig: Rig, meshes: list, backgrounds: list) -> list:
    """
    render_meshes for every sensor, the sensors shared between the cores: a list of (depth_mm, parts, object_ids) per sensor.
    """
def rigid_align(a: collections.abc.Sequence[typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"]], b: collections.abc.Sequence[typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"]], weights: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex] = []) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 4]"]:
    """
    b_from_a (4x4) minimising sum w |R a + t - b|^2 (Kabsch / Umeyama without scale).
    """
def run_capture(model: str, rig: str = '', source: str = 'devices', sequence: str = '', background: str = '', record: str = '', out: str = '', udp: str = '', seconds: typing.SupportsFloat | typing.SupportsIndex = 0.0, max_frame_sets: typing.SupportsInt | typing.SupportsIndex = 0, realtime: bool = True, voxel_size_m: typing.SupportsFloat | typing.SupportsIndex = 0.0, threads: typing.SupportsInt | typing.SupportsIndex = 0, status_interval_ms: typing.SupportsInt | typing.SupportsIndex = 1000, on_status: collections.abc.Callable | None = None, on_log: collections.abc.Callable | None = None, on_line: collections.abc.Callable | None = None, on_frame_set: collections.abc.Callable | None = None, keep_voxels: bool = False, pipeline_workers: typing.SupportsInt | typing.SupportsIndex = 2, heading_search: str = 'adaptive') -> dict:
    """
    Live capture, as voxmocap-capture runs it (its --help says what each option means): frame sets from 'devices', a recording folder or a dataset folder, one skeleton line each to `out` (JSON Lines) and/or `udp` (host:port). on_status(dict) is called once a status interval with the status line and its figures, on_log(str) with the set-up messages, on_line(str) with each skeleton line (from another thread; it counts as an output, so a viewer alone needs neither file nor UDP), on_frame_set(frame, timestamp_us, depths, persons) with each processed frame set on the pipeline thread, which waits for it (depths: per rig sensor a copied (H, W) uint16 array or None where missing; persons: dicts of id, joints_m, found, confidence, and with keep_voxels the voxels' world centres, most likely parts and voxel size, else None). A callback that raises stops the capture and its exception is raised here. Ctrl-C stops it cleanly. Returns the summary (the --summary-json object). ValueError/RuntimeError before capture for a bad model, rig, source or output.
    """
def segment_frame_set(rig: Rig, depths: list, backgrounds: list, config: SegmentConfig = ...) -> Segmentation:
    """
    Segments one frame set: per sensor a (H, W) uint16 depth and background (views, not copied).
    """
def train_forest(frames: list, config: ForestTrainConfig, progress: typing.Any = None) -> Forest:
    """
    Trains a forest on frames [(occupancy (nx,ny,nz) uint8, indices (N,3) int32, labels (N,) uint8[, position_reference (ix, iy, iz)[, mirror_x]])], read in place (views); position tests need the references. mirror_x=True: the frame is the grid and indices reflected along x (labels and reference given as the reflection's), without a copy. progress(ForestTrainProgress) is called with the GIL held, once per tree level.
    """
def train_pixel_forest(images: list, config: ForestTrainConfig, pixel_config: PixelFeatureConfig = ..., progress: typing.Any = None) -> PixelForest:
    """
    Trains a depth-pixel forest on images [(depth_mm (H,W) uint16, mask (H,W) uint8, pixels (N,2) int32 (col, row), labels (N,) uint8)], read in place, with the same trainer as the voxel forest (config.test_family is forced to THRESHOLD). progress(ForestTrainProgress) once per tree level.
    """
def turn_to_heading(carved: CarveResult, yaw_rad: typing.SupportsFloat | typing.SupportsIndex, pivot_m: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[2, 1]"]) -> CarveResult:
    """
    The carved person turned by -yaw about the vertical through pivot, resampled into a new grid.
    """
def vector_kernel_available() -> bool:
    """
    Whether this CPU runs a vector forest inference kernel (AVX2 or AVX-512).
    """
def vector_kernel_name() -> str:
    """
    The kernel that inference runs by default: 'avx512' where the CPU has it, else 'scalar' (the AVX2 kernel is slower than the scalar one); the environment variable VOXMOCAP_FOREST_KERNEL=avx2|scalar sets it instead (read once).
    """
def voxel_feature_codes(occupancy: typing.Any, indices: typing.Any, offsets: typing.Any) -> numpy.ndarray:
    """
    The voxel feature (paper eq. 1): codes (N, K) uint8 of voxels (N, 3) int32 for K offset sets (K, 15) int32 (dx, dy, dz x 5). A new array.
    """
def world_from_floor(floor: FloorPlane, forward: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"], centre: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 4]"]:
    """
    world_from_frame (4x4): Z the floor's normal, floor at 0, x = forward on the floor, origin under centre.
    """
def write_oni_sound_prefix(path: str, out: str) -> int:
    """
    Writes the whole frames of a cut-off or damaged .oni file to out as a file OpenNI2 plays (an end record, the header's node count); returns how many. RuntimeError naming the file when none is whole.
    """
def write_png16(path: str, image: typing.Any, compression: typing.SupportsInt | typing.SupportsIndex = 1) -> None:
    """
    Writes an (H, W) uint16 image as a 16-bit PNG.
    """
def write_png8(path: str, image: typing.Any, compression: typing.SupportsInt | typing.SupportsIndex = 1) -> None:
    """
    Writes an (H, W) uint8 image as an 8-bit PNG.
    """
FOLLOW_MAX_GAP_US: int = 500000
FOREST_FORMAT_VERSION: int = 1
JOINT_NAMES: list = ['head', 'r_shoulder', 'r_elbow', 'r_wrist', 'l_shoulder', 'l_elbow', 'l_wrist', 'r_hip', 'r_knee', 'r_foot', 'l_hip', 'l_knee', 'l_foot']
JOINT_PARENTS: list = [-1, -1, 1, 2, -1, 4, 5, -1, 7, 8, -1, 10, 11]
NUM_PARTS: int = 27
