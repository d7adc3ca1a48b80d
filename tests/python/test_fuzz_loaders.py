"""Property-based fuzzing of the Python loaders (hypothesis): rig.json, BVH, DeepMimic JSON,
dataset folders (dataset.json, joints.csv, timestamps.csv, PNGs) and skeleton streams (the
JSON Lines that capture writes and export reads). Inputs are mutations of
real files (the shared motion capture when present, else the built-in samples; a dataset the
writer produced); every input must load or fail with the loader's own error (a ValueError
subclass naming the file), never another exception, a hang or a runaway allocation.

VOXMOCAP_FUZZ_EXAMPLES sets the inputs a loader (default 60; tools/fuzz.sh runs more). Every
failure hypothesis finds is kept in its example database and shrunk to a minimal input; add
it as a regular test."""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from shared_data import MOCAP  # noqa: E402
from voxmocap import _core  # noqa: E402
from voxmocap.export.stream import (StreamError, frame_to_line, parse_skeleton_stream,  # noqa: E402
                                    person_from_arrays, SkeletonFrame)
from voxmocap.io.bvh import BvhError, parse_bvh  # noqa: E402
from voxmocap.io.dataset import Dataset, DatasetError, DatasetWriter, SequenceWriter  # noqa: E402
from voxmocap.io.deepmimic import HUMANOID3D_JOINTS, DeepMimicError, parse_deepmimic  # noqa: E402
from voxmocap.io.rig import load_rig, rig_from_dict, ring_rig  # noqa: E402
from voxmocap.skeleton import NUM_JOINTS  # noqa: E402

EXAMPLES = int(os.environ.get("VOXMOCAP_FUZZ_EXAMPLES", "60"))
FUZZ = settings(max_examples=EXAMPLES, deadline=None, derandomize="VOXMOCAP_FUZZ_EXAMPLES" not in os.environ,
                suppress_health_check=list(HealthCheck))
TRIED: dict[str, int] = {}


def _count(name: str) -> None:
    TRIED[name] = TRIED.get(name, 0) + 1


@pytest.fixture(scope="module", autouse=True)
def _report():
    yield
    if TRIED:
        print("\nfuzz inputs tried: " + ", ".join(f"{k} {v}" for k, v in sorted(TRIED.items())))


# --- mutations ---------------------------------------------------------------------------

ODD_VALUES = [None, True, 0, -1, 1, 2**31, 2**32 + 640, 2**63, 2**64 - 1, -2**63, 1e12, 12.7, -0.0, 1e308,
              float("nan"), float("inf"), "", "13", "..", "../x", "/abs", "a/b", "\x00", "é" * 3, [], {}, [1, 2],
              {"a": 1}]


def _paths(value, prefix=()):
    yield prefix
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(value, list):
        for i, v in enumerate(value[:40]):
            yield from _paths(v, prefix + (i,))


def _set(root, path, new):
    if not path:
        return new
    node = root
    for key in path[:-1]:
        node = node[key]
    if new is _DELETE:
        del node[path[-1]]
    else:
        node[path[-1]] = new
    return root


_DELETE = object()


@st.composite
def json_mutation(draw, original):
    """original with a few leaves replaced by odd values, keys deleted or lists cut."""
    value = json.loads(json.dumps(original))
    for _ in range(draw(st.integers(1, 4))):
        paths = list(_paths(value))
        path = draw(st.sampled_from(paths))
        action = draw(st.integers(0, 4))
        if action <= 2 or not path:
            new = draw(st.one_of(st.sampled_from(ODD_VALUES), st.integers(), st.floats(), st.text(max_size=8)))
            value = _set(value, path, new)
        elif action == 3:
            value = _set(value, path, _DELETE)
        else:
            parent = value
            for key in path[:-1]:
                parent = parent[key]
            if isinstance(parent, list):
                value = _set(value, path[:-1], parent[: draw(st.integers(0, len(parent)))] * draw(st.integers(0, 2)))
    return value


@st.composite
def text_mutation(draw, original: str):
    """original with tokens replaced, lines deleted/duplicated, or cut short."""
    lines = original.splitlines()
    for _ in range(draw(st.integers(1, 5))):
        if not lines:
            break
        i = draw(st.integers(0, len(lines) - 1))
        action = draw(st.integers(0, 5))
        if action == 0:
            del lines[i]
        elif action == 1:
            lines.insert(i, lines[i])
        elif action == 2:
            words = lines[i].split() or [""]
            j = draw(st.integers(0, len(words) - 1))
            words[j] = draw(st.sampled_from(["1e9", "-1", "0", "nan", "inf", "1e308", "{", "}", "ROOT", "JOINT",
                                             "End", "Site", "CHANNELS", "99", "Frames:", "Time:", "x", "\u00e9"]))
            lines[i] = " ".join(words)
        elif action == 3:
            lines = lines[: i + 1]
        elif action == 4:
            lines[i] = lines[i][: draw(st.integers(0, len(lines[i])))]
        else:
            lines.insert(i, draw(st.text(max_size=20)))
    return "\n".join(lines) + draw(st.sampled_from(["", "\n"]))


# --- rig.json ------------------------------------------------------------------------------

RIG = json.loads(ring_rig(num_sensors=2, seed=0).to_json())


@FUZZ
@given(json_mutation(RIG))
def test_fuzz_rig_dict(data):
    _count("rig")
    try:
        rig_from_dict(data)
    except ValueError:
        pass


@FUZZ
@given(st.binary(max_size=200) | json_mutation(RIG).map(lambda d: json.dumps(d).encode()))
def test_fuzz_rig_file(data):
    _count("rig file")
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "rig.json"
        path.write_bytes(data)
        try:
            load_rig(path)
        except ValueError as e:
            assert "rig.json" in str(e)


# --- BVH -----------------------------------------------------------------------------------

SMALL_BVH = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Chest
  {
    OFFSET 0 10 0
    CHANNELS 3 Xrotation Yrotation Zrotation
    End Site
    {
      OFFSET 0 4 0
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.0333333
0 90 0 0 0 0 1 2 3
1 91 0 5 0 0 1 2 3
2 92 0 10 0 0 1 2 3
"""


def _bvh_seeds() -> list[str]:
    seeds = [SMALL_BVH]
    if MOCAP.is_dir():
        for path in sorted(MOCAP.glob("*/*.bvh"))[:6]:
            lines = path.read_text(errors="replace").splitlines()
            motion = next(i for i, l in enumerate(lines) if l.strip().upper().startswith("MOTION"))
            # The hierarchy and a few frames: the whole file is slow to mutate and parse.
            head = lines[: motion + 1] + ["Frames: 4"] + lines[motion + 2: motion + 7]
            seeds.append("\n".join(head) + "\n")
    return seeds


@FUZZ
@given(st.sampled_from(_bvh_seeds()).flatmap(text_mutation))
def test_fuzz_bvh(text):
    _count("bvh")
    try:
        parse_bvh(text, source="fuzz.bvh")
    except BvhError as e:
        assert "fuzz.bvh" in str(e)


# --- DeepMimic -----------------------------------------------------------------------------

def _deepmimic_seeds() -> list[dict]:
    rng = np.random.default_rng(0)
    frames = []
    for _ in range(3):
        frame = [0.0333, 0.0, 0.9, 0.0, 1.0, 0.0, 0.0, 0.0]  # duration, root position, root rotation
        for _, parent, kind, _ in HUMANOID3D_JOINTS:
            if parent < 0 or kind == "fixed":
                continue
            if kind == "spherical":
                q = rng.normal(size=4)
                frame += [float(v) for v in q / np.linalg.norm(q)]
            else:
                frame.append(float(rng.uniform(-1, 1)))
        frames.append(frame)
    seeds = [{"Loop": "wrap", "Frames": frames}]
    if MOCAP.is_dir():
        for path in sorted((MOCAP / "deepmimic").glob("humanoid3d_*.txt"))[:4]:
            clip = json.loads(path.read_text())
            clip["Frames"] = clip["Frames"][:4]
            seeds.append(clip)
    return seeds


DEEPMIMIC_SEEDS = _deepmimic_seeds()


def test_deepmimic_seeds_parse():
    for seed in DEEPMIMIC_SEEDS:
        parse_deepmimic(seed, source="seed")


@FUZZ
@given(st.sampled_from(DEEPMIMIC_SEEDS).flatmap(json_mutation))
def test_fuzz_deepmimic(data):
    _count("deepmimic")
    try:
        parse_deepmimic(data, source="fuzz.txt")
    except DeepMimicError as e:
        assert "fuzz.txt" in str(e)


# --- dataset folders -----------------------------------------------------------------------

def _small_rig():
    rig = json.loads(ring_rig(num_sensors=2, seed=0).to_json())
    for s in rig["sensors"]:
        s.update(width=16, height=12, fx=14.3, fy=14.3, cx=7.5, cy=5.5)
    return rig_from_dict(rig)


@pytest.fixture(scope="module")
def dataset_seed(tmp_path_factory):
    path = tmp_path_factory.mktemp("seed") / "ds"
    rig = _small_rig()
    writer = DatasetWriter(path, rig, frame_rate_hz=30.0)
    rng = np.random.default_rng(1)
    writer.write_background(0, [np.full((12, 16), 3000, np.uint16) for _ in rig.sensors])
    seq = SequenceWriter(path, "walk", [s.name for s in rig.sensors], with_labels=True)
    for f in range(3):
        depths = [rng.integers(500, 4000, (12, 16)).astype(np.uint16) for _ in rig.sensors]
        labels = [rng.integers(0, 5, (12, 16)).astype(np.uint8) for _ in rig.sensors]
        seq.write_frame(f, depths, labels, rng.normal(size=(NUM_JOINTS, 3)), 33333 * f)
    writer.add_sequence(seq.close())
    writer.close()
    return path


def _read_everything(path: Path) -> None:
    ds = Dataset(path)
    ds.backgrounds()
    for seq in ds.sequences():
        for f in range(min(seq.num_frames, 5)):
            seq.depth(f)
            seq.labels(f)


def _mutate_csv(draw, text: str) -> str:
    return draw(text_mutation(text.replace(",", " , "))).replace(" , ", ",")


@st.composite
def dataset_mutation(draw, seed: Path):
    """Which file to break and how: ('dataset.json', obj) / ('joints.csv', text) / ..."""
    target = draw(st.sampled_from(["dataset.json", "walk/joints.csv", "walk/timestamps.csv", "png"]))
    if target == "dataset.json":
        original = json.loads((seed / "dataset.json").read_text())
        return target, json.dumps(draw(st.one_of(json_mutation(original), st.sampled_from([[], "x", 1, None]))))
    if target == "png":
        png = draw(st.sampled_from(sorted(str(p.relative_to(seed)) for p in seed.rglob("*.png"))))
        data = bytearray((seed / png).read_bytes())
        for _ in range(draw(st.integers(1, 3))):
            i = draw(st.integers(0, len(data) - 1))
            data[i] = draw(st.integers(0, 255))
        cut = draw(st.integers(0, len(data)))
        return png, bytes(data[: cut if draw(st.booleans()) else len(data)])
    return target, _mutate_csv(draw, (seed / target).read_text())


def test_fuzz_dataset(dataset_seed):
    @FUZZ
    @given(dataset_mutation(dataset_seed))
    def run(change):
        _count("dataset")
        name, content = change
        with tempfile.TemporaryDirectory() as d:
            path = Path(d) / "ds"
            shutil.copytree(dataset_seed, path)
            target = path / name
            target.write_bytes(content if isinstance(content, bytes) else content.encode())
            try:
                _read_everything(path)
            except DatasetError as e:
                assert str(path) in str(e), e

    _read_everything(dataset_seed)
    run()


# --- skeleton streams (JSON Lines) ---------------------------------------------------------

def _stream_seed() -> list[dict]:
    """Three lines as capture writes them: two people with a missing joint, one lost sensor."""
    rng = np.random.default_rng(5)
    frames = []
    for f in range(3):
        joints = rng.uniform(-1, 2, (NUM_JOINTS, 3))
        joints[f + 2] = np.nan
        persons = [person_from_arrays(1, joints, rng.uniform(0, 1, NUM_JOINTS)),
                   person_from_arrays(2, joints + 1.0, rng.uniform(0, 1, NUM_JOINTS))]
        frames.append(json.loads(frame_to_line(SkeletonFrame(33333 * f, f, persons, ["a", "b"] if f else ["a"]))))
    return frames


STREAM = _stream_seed()


@FUZZ
@given(st.lists(json_mutation(STREAM[0]), min_size=0, max_size=2), st.integers(0, 200), st.booleans())
def test_fuzz_skeleton_stream(mutated, cut, raw_cut):
    _count("skeleton stream")
    lines = [json.dumps(x) for x in STREAM[1:]] + [json.dumps(x, allow_nan=True) for x in mutated]
    text = "\n".join(lines) + "\n"
    if raw_cut:
        text = text[: max(0, len(text) - cut)]  # a file cut short, anywhere
    try:
        stream = parse_skeleton_stream(text, "fuzz.jsonl")
    except StreamError as e:
        assert "fuzz.jsonl: line " in str(e), e
        return
    # What was read writes back and reads again the same (to the written precision).
    again = parse_skeleton_stream("".join(frame_to_line(f) for f in stream.frames), "again.jsonl")
    assert not again.truncated and len(again.frames) == len(stream.frames)
    for a, b in zip(stream.frames, again.frames):
        assert (a.timestamp_us, a.frame, a.sensors, a.sequence) == (b.timestamp_us, b.frame, b.sensors, b.sequence)
        assert [p.id for p in a.persons] == [p.id for p in b.persons]
        for p, q in zip(a.persons, b.persons):
            assert np.array_equal(np.isnan(p.joints_m), np.isnan(q.joints_m))
            np.testing.assert_allclose(p.joints_m, q.joints_m, atol=1e-6, equal_nan=True)
            np.testing.assert_allclose(p.confidence, q.confidence, atol=1e-4)
            assert np.all((p.confidence >= 0) & (p.confidence <= 1))
