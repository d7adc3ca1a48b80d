"""Mapping any humanoid skeleton onto the retargeting's landmarks.

:mod:`voxmocap.studio.retarget` knows a few skeleton namings by their exact joint names. Any
other humanoid (Mixamo, Character Creator / iClone, Rokoko, Xsens, OptiTrack Motive, Rigify,
3ds Max Biped, Vicon / ASF, ...) is mapped here, in three layers:

1. **Structure** finds the limbs: the five extremities are the leaves at the end of the five
   longest branches of the rest skeleton (helper bones such as twist, roll or mesh bones
   left out); the three whose common ancestor is deepest are the arms and the head (the
   head the shortest of them, from that junction, the chest), the other two the legs; the
   pelvis is where legs and spine meet.
2. **Names** place the joints on each limb when they can: side tokens (``l``/``r``/``left``/
   ``right``, ``L_``, ``.L``, ``lThigh``, ``LThigh``...) after any prefix (``mixamorig:``,
   ``CC_Base_``, ``Bip01 ``, ``DEF-``...), and synonyms (knee: calf, shin, leg, lowerleg,
   tibia; ankle: foot; elbow: forearm, lowerarm, radius; wrist: hand; head, neck, pelvis,
   hips; thumb, middle finger). Where names fail, **geometry** does: hip, knee and ankle
   (shoulder, elbow, wrist) are the three joints of the limb's chain that span the longest
   straight run in the rest pose with the two segments in human proportion (thigh about the
   shin, upper arm about 1.2 forearms); the side of a limb comes from the rest pose (up from
   the feet to the head, forward along the feet, left = up x forward).
3. **A user's bone map** (``{"l_knee": "Knee_Left", ...}``, keys: :data:`LANDMARKS` and
   :data:`OPTIONAL_LANDMARKS`, or anny's bone names as aliases) overrides whatever the first two
   layers found, and is enough on its own when they fail.

:func:`map_skeleton` returns the landmarks and the anny bone sources built from them; a
skeleton it cannot place raises :class:`SkeletonMapError` (retarget raises it as its
RetargetError) naming the landmarks it could not place and the file's joints left over.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

__all__ = ["LANDMARKS", "OPTIONAL_LANDMARKS", "BONE_MAP_ALIASES", "SkeletonMap", "SkeletonMapError",
           "map_skeleton", "load_bone_map", "name_side", "name_role"]


class SkeletonMapError(ValueError):
    """A skeleton whose landmarks cannot be placed, or a bad bone map."""

# What a mapping must place (file joints), in the names of voxmocap's skeleton where it has
# them; pelvis: where the legs and the spine meet (its rotation turns anny's pelvis).
LANDMARKS: tuple[str, ...] = (
    "pelvis", "neck", "head",
    "l_hip", "l_knee", "l_ankle", "r_hip", "r_knee", "r_ankle",
    "l_shoulder", "l_elbow", "l_wrist", "r_shoulder", "r_elbow", "r_wrist")
# What it places when the skeleton has it: chest = where the arms branch off the spine,
# collar = the clavicle's first joint, hand = the joint the hand points at (middle finger),
# finger = the next joint of that finger.
OPTIONAL_LANDMARKS: tuple[str, ...] = (
    "chest", "head_end", "l_toe", "r_toe", "l_collar", "r_collar", "l_hand", "r_hand",
    "l_finger", "r_finger", "l_thumb", "r_thumb")

# anny's bone names (and a few common ones) accepted as bone-map keys.
BONE_MAP_ALIASES: dict[str, str] = {
    "Hips": "pelvis", "Neck": "neck", "Head": "head", "Spine1": "chest", "chest": "chest",
    **{f"{S}{a}": f"{s}_{b}" for S, s in (("Left", "l"), ("Right", "r")) for a, b in (
        ("UpLeg", "hip"), ("Leg", "knee"), ("Foot", "ankle"), ("ToeBase", "toe"),
        ("Shoulder", "collar"), ("Arm", "shoulder"), ("ForeArm", "elbow"), ("Hand", "wrist"),
        ("FingerBase", "hand"), ("HandFinger1", "finger"))},
    "LThumb": "l_thumb", "RThumb": "r_thumb",
}


# ----------------------------------------------------------------------------------------
# Names

_SIDE_WORDS = {"l": "l", "left": "l", "lft": "l", "r": "r", "right": "r", "rt": "r", "rgt": "r"}
# Words that say nothing about the joint's role (prefixes of tools, end sites).
_NOISE = {"mixamorig", "cc", "base", "bip", "def", "org", "character", "skeleton", "end", "nub",
          "site", "joint", "jnt", "bone", "j", "b"}
# A joint whose name has one of these is a helper (twist, mesh, facial or prop bone): never an
# extremity of its own, though a chain may pass through it.
_HELPER = ("twist", "roll", "share", "rigmesh", "helper", "ctrl", "control", "pole", "mch",
           "prop", "weapon", "breast", "jaw", "eye", "tongue", "teeth", "hair", "tail",
           "ponytail", "cloth", "skirt", "bend", "corrective", "ik")
# A leading l/r glued to a part word ("lfemur", "rhipjoint"): the side is split off only when
# the remainder names a limb part.
_PART_WORDS = ("femur", "tibia", "foot", "toe", "humerus", "radius", "ulna", "wrist", "hand",
               "clavicle", "collar", "finger", "thumb", "hip", "thigh", "shin", "calf", "knee",
               "arm", "leg", "shoulder", "elbow", "ankle", "shldr", "index", "middle", "ring",
               "pinky", "ball")

_CAMEL = re.compile(r"[A-Z]+(?![a-z])|[A-Z][a-z]*|[a-z]+|\d+")


def _tokens(name: str) -> list[str]:
    """Lower-case words of a joint name: separators, camel case and digits split."""
    name = name.rsplit(":", 1)[-1]
    out: list[str] = []
    for part in re.split(r"[\s_.\-|/]+", name):
        if not part:
            continue
        # "LThigh", "LUArm", "RHipJoint": a capital side letter glued to a capitalised word.
        m = re.match(r"^([LR])(?=[A-Z][a-z]|[A-Z]{2}[a-z])", part)
        if m:
            out.append(m.group(1).lower())
            part = part[1:]
        out += [t.lower() for t in _CAMEL.findall(part)]
    return out


def _split_side(tokens: list[str]) -> tuple[str | None, list[str]]:
    sides = {_SIDE_WORDS[t] for t in tokens if t in _SIDE_WORDS}
    rest = [t for t in tokens if t not in _SIDE_WORDS]
    if len(sides) == 1:
        return sides.pop(), rest
    if not sides:
        for i, t in enumerate(rest):
            for word, side in (("left", "l"), ("right", "r"), ("l", "l"), ("r", "r")):
                tail = t[len(word):]
                if t.startswith(word) and len(tail) >= 3 and not t.startswith("lower") \
                        and any(p in tail for p in _PART_WORDS):
                    return side, rest[:i] + [tail] + rest[i + 1:]
    return None, rest


def name_side(name: str) -> str | None:
    """'l', 'r' or None: the side a joint name gives."""
    side, rest = _split_side(_tokens(name))
    # Xsens's vertebrae (L5, L3) and the like: a side letter with nothing but a number.
    if side is not None and not [t for t in rest if not t.isdigit() and t not in _NOISE]:
        return None
    return side


def _words(name: str) -> list[str]:
    _, rest = _split_side(_tokens(name))
    return [t for t in rest if not t.isdigit() and t not in _NOISE]


def _is_helper(name: str) -> bool:
    low = name.lower()
    words = set(_tokens(name))
    return any(h in words for h in _HELPER) or any(h in low for h in _HELPER if len(h) > 3)


def name_role(name: str) -> str | None:
    """The role a joint name gives (None when it gives none): 'thumb', 'middle', 'finger',
    'elbow', 'upperarm', 'collar', 'wrist', 'toe', 'knee', 'hip', 'ankle', 'head', 'neck',
    'pelvis', 'spine'."""
    w = _words(name)
    c = "".join(w)
    if not c:
        return None
    side = name_side(name)

    def has(*subs):
        return any(s in c for s in subs)
    if has("thumb"):
        return "thumb"
    if has("middle") or (w and w[0] == "mid"):
        return "middle"
    if has("index", "ring", "pinky", "pinkie", "little", "finger", "carpal"):
        return "finger"
    if has("forearm", "lowerarm", "loarm", "elbow", "radius", "ulna") or c in ("farm", "fore"):
        return "elbow"
    if has("upperarm", "uparm", "humerus") or c in ("uarm", "arm", "shldr"):
        return "upperarm"
    if has("clavicle", "collar", "clav"):
        return "collar"
    if has("hand", "wrist", "palm"):
        return "wrist"
    if has("toe", "ball"):
        return "toe"
    if has("calf", "shin", "knee", "lowerleg", "loleg", "tibia", "crus") or c == "leg":
        return "knee"
    if has("thigh", "upleg", "upperleg", "femur") or (side and has("hip")):
        return "hip"
    if has("foot", "ankle"):
        return "ankle"
    if has("head"):
        return "head"
    if has("neck"):
        return "neck"
    if c in ("hips", "hip", "pelvis", "hipjoint") or c.endswith("pelvis"):
        return "pelvis"
    if has("spine", "chest", "abdomen", "torso", "waist", "thorax", "back") or c == "ab":
        return "spine"
    return None


# ----------------------------------------------------------------------------------------
# The result

@dataclasses.dataclass
class SkeletonMap:
    """Landmarks (LANDMARKS and those of OPTIONAL_LANDMARKS the skeleton has: file joint
    names) and, per landmark, how it was placed ('names', 'geometry', 'bone map')."""

    landmarks: dict[str, str]
    how: dict[str, str]
    spine: list[str]            # joints from the pelvis to the neck
    neck_chain: list[str]       # joints from the neck to the head
    root: str                   # the joint whose rotation turns anny's pelvis (the junction)

    def sources(self) -> dict[str, tuple[str | None, str | None, str | None]]:
        """anny's bone sources, bone -> (start, end, twist) joint names (retarget's
        BoneSource fields: a segment whose direction the bone takes, or none and the joint
        whose rotation it follows)."""
        lm = self.landmarks
        t: dict[str, tuple] = {}
        pel = lm["pelvis"]

        def seg(a, b, twist=None):
            return (a, b, a if twist is None else twist)

        def follow(twist=None):
            return (None, None, twist)

        for side, S, ab in (("l", "Left", "L"), ("r", "Right", "R")):
            g = lambda k: lm.get(f"{side}_{k}")  # noqa: E731
            # Rigid with the pelvis (or the joint the thigh hangs from): the junction need
            # not be where anny's pelvis bone starts (a Biped's Spine), and a direction from
            # it would move the hip joint.
            t[f"{ab}HipJoint"] = follow(self._first_below(pel, g("hip")))
            t[f"{S}UpLeg"] = seg(g("hip"), g("knee"))
            t[f"{S}Leg"] = seg(g("knee"), g("ankle"))
            t[f"{S}Foot"] = follow(g("ankle"))
            t[f"{S}ToeBase"] = follow(g("toe"))
            t[f"{S}Shoulder"] = seg(g("collar"), g("shoulder")) if g("collar") else follow()
            t[f"{S}Arm"] = seg(g("shoulder"), g("elbow"))
            t[f"{S}ForeArm"] = seg(g("elbow"), g("wrist"))
            t[f"{S}Hand"] = seg(g("wrist"), g("hand")) if g("hand") else follow(g("wrist"))
            t[f"{ab}Thumb"] = follow(g("thumb"))
            t[f"{S}FingerBase"] = follow(g("hand"))
            t[f"{S}HandFinger1"] = follow(g("finger"))
        for bone, (a, b) in zip(("LowerBack", "Spine", "Spine1"), _split_chain(self.spine, 3)):
            t[bone] = seg(a, b)
        for bone, (a, b) in zip(("Neck", "Neck1"), _split_chain(self.neck_chain, 2)):
            t[bone] = seg(a, b)
        t["Head"] = seg(lm["head"], lm["head_end"]) if lm.get("head_end") else \
            follow(lm["head"])
        return t

    _parents: dict = dataclasses.field(default_factory=dict, repr=False)

    def _first_below(self, top: str, joint: str | None) -> str:
        """The joint right below ``top`` on the way down to ``joint`` (top when it is joint's
        parent): the rotation anny's hip joint bone twists with."""
        if joint is None:
            return top
        j = joint
        while self._parents.get(j) not in (None, top):
            j = self._parents[j]
        return j if self._parents.get(j) == top and j != joint else top


def _split_chain(chain: list[str], parts: int) -> list[tuple[str, str]]:
    """``parts`` segments along a chain of joints (repeating segments when it is short)."""
    k = len(chain) - 1
    if k <= 0:
        return [(chain[0], chain[0])] * parts
    if k < parts:
        segs = [(chain[i], chain[i + 1]) for i in range(k)]
        return segs + [segs[-1]] * (parts - k)
    cuts = [round(i * k / parts) for i in range(parts + 1)]
    return [(chain[cuts[i]], chain[cuts[i + 1]]) for i in range(parts)]


# ----------------------------------------------------------------------------------------
# The mapping

class _Tree:
    def __init__(self, names: Sequence[str], parents: Sequence[int], rest: np.ndarray,
                 end_site: Sequence[bool] | None = None):
        self.names = list(names)
        self.parents = [int(p) for p in parents]
        self.rest = np.asarray(rest, dtype=np.float64)
        self.end_site = list(end_site) if end_site is not None else [False] * len(self.names)
        n = len(self.names)
        self.children = [[] for _ in range(n)]
        for j, p in enumerate(self.parents):
            if p >= 0:
                self.children[p].append(j)
        self.depth = [0] * n
        self.dist = np.zeros(n)        # path length from the root along the rest offsets
        for j in range(n):
            p = self.parents[j]
            if p >= 0:
                self.depth[j] = self.depth[p] + 1
                self.dist[j] = self.dist[p] + float(np.linalg.norm(self.rest[j] - self.rest[p]))
        helper = [_is_helper(nm) for nm in self.names]
        # Usable: not a helper, or a helper some non-helper joint hangs from.
        self.usable = [not h for h in helper]
        for j in reversed(range(n)):
            p = self.parents[j]
            if p >= 0 and self.usable[j]:
                self.usable[p] = True
        self.size = float(np.ptp(self.rest, axis=0).max()) if n else 0.0

    def ancestors(self, j: int) -> list[int]:
        """j and its ancestors, j first."""
        out = [j]
        while self.parents[out[-1]] >= 0:
            out.append(self.parents[out[-1]])
        return out

    def lca(self, *joints: int) -> int:
        common = set(self.ancestors(joints[0]))
        for j in joints[1:]:
            common &= set(self.ancestors(j))
        return max(common, key=lambda a: self.depth[a])

    def path(self, top: int, bottom: int) -> list[int]:
        """Joints from top down to bottom (top an ancestor of bottom)."""
        up = self.ancestors(bottom)
        if top not in up:
            raise ValueError("not an ancestor")
        return list(reversed(up[: up.index(top) + 1]))

    def leaves(self) -> list[int]:
        return [j for j in range(len(self.names)) if self.usable[j]
                and not any(self.usable[c] for c in self.children[j])]

    def is_descendant(self, j: int, top: int) -> bool:
        return top in self.ancestors(j)


class _Failure(Exception):
    pass


def _extremities(tree: _Tree, count: int = 9) -> list[int]:
    """The leaves ending the longest branches, greedily (the first the farthest from the
    root, then each the farthest from the tree the earlier ones span)."""
    leaves = tree.leaves()
    if len(leaves) < 5:
        raise _Failure(f"only {len(leaves)} chain ends (a humanoid has five: two legs, two arms, a head)")
    chosen: list[int] = []
    spanned: set[int] = set()
    for _ in range(min(count, len(leaves))):
        best, best_len = None, -1.0
        for leaf in leaves:
            if leaf in chosen:
                continue
            attach = next((a for a in tree.ancestors(leaf) if a in spanned), None)
            length = tree.dist[leaf] - (tree.dist[attach] if attach is not None else 0.0)
            if length > best_len + 1e-12:
                best, best_len = leaf, length
        chosen.append(best)
        spanned.update(tree.ancestors(best))
    return chosen


def _topology(tree: _Tree, ends: list[int]) -> dict[str, int]:
    """Which extremity is what, and the chest and pelvis junctions: of the candidate chain
    ends, two arms and a head that branch apart at one joint (the chest: each pair's common
    ancestor), and two legs outside the chest's subtree, the longest such five in all."""
    best, best_len = None, -1.0
    for i, a in enumerate(ends):
        for j in range(i + 1, len(ends)):
            b = ends[j]
            for c in ends[j + 1:]:
                chest = tree.lca(a, b)
                if tree.lca(a, c) != chest or tree.lca(b, c) != chest:
                    continue
                upper_len = sum(tree.dist[e] - tree.dist[chest] for e in (a, b, c))
                rest = [e for e in ends if e not in (a, b, c) and not tree.is_descendant(e, chest)]
                for x, l1 in enumerate(rest):
                    for l2 in rest[x + 1:]:
                        pelvis = tree.lca(l1, l2, chest)
                        total = upper_len + tree.dist[l1] + tree.dist[l2] - 2 * tree.dist[pelvis]
                        if total > best_len:
                            best, best_len = (chest, (a, b, c), [l1, l2], pelvis), total
    if best is None:
        raise _Failure("no two legs, two arms and a head among the chain ends "
                       + ", ".join(tree.names[e] for e in ends))
    chest, upper, legs, pelvis = best
    head = min(upper, key=lambda e: tree.dist[e] - tree.dist[chest])
    arms = [e for e in upper if e != head]
    return {"chest": chest, "pelvis": pelvis, "head_leaf": head, "arm_a": arms[0], "arm_b": arms[1],
            "leg_a": legs[0], "leg_b": legs[1]}


def _on_line(p: np.ndarray, a: np.ndarray, b: np.ndarray, tol: float) -> bool:
    d = b - a
    n = float(np.dot(d, d))
    if n == 0:
        return False
    t = float(np.clip(np.dot(p - a, d) / n, 0.0, 1.0))
    return float(np.linalg.norm(p - (a + t * d))) <= tol * math.sqrt(n)


def _limb(tree: _Tree, path: list[int], root_role: str, mid_role: str, end_role: str, ratio: float,
          stop_at_branch: bool) -> tuple[tuple[int, int, int], dict[str, str]]:
    """(root, middle, end) joints of a limb chain (hip, knee, ankle or shoulder, elbow, wrist):
    named middle and end joints where the names give them, else the longest straight pair of
    segments in the rest pose whose lengths are in proportion ``ratio`` (upper / lower)."""
    pos = tree.rest
    cand = path[1:]
    roles = [name_role(tree.names[j]) for j in cand]
    how = {}
    named_mid = next((i for i, r in enumerate(roles) if r == mid_role), None)
    named_roots = {i for i, r in enumerate(roles) if r == root_role}
    named_end = None
    if named_mid is not None:
        named_end = next((i for i in range(named_mid + 1, len(cand)) if roles[i] == end_role), None)

    def length(i, k):
        return float(np.linalg.norm(pos[cand[k]] - pos[cand[i]]))

    def straight(i, k):
        return all(_on_line(pos[cand[x]], pos[cand[i]], pos[cand[k]], 0.08) for x in range(i + 1, k))
    ends = range(len(cand))
    if stop_at_branch:
        # A hand branches into fingers: the wrist is at or above the branching.
        branch = next((i for i, j in enumerate(cand)
                       if sum(tree.usable[c] for c in tree.children[j]) >= 2), None)
        if branch is not None:
            ends = range(branch + 1)
    best, best_score = None, -1.0
    for m in ([named_mid] if named_mid is not None else range(1, len(cand) - 1)):
        for e in ([named_end] if named_end is not None else [e for e in ends if e > m]):
            lower = length(m, e)
            if lower <= 1e-9 * max(tree.size, 1e-9):
                continue
            fixed = named_mid is not None and named_end is not None
            for a in range(m):
                upper = length(a, m)
                if upper <= 0:
                    continue
                r = upper / lower / ratio
                if fixed:
                    # The root: a joint named as one, on a straight run to the middle, in
                    # proportion (a CMU LHipJoint or a Rigify twist segment is not the hip).
                    score = -abs(math.log(r)) - 10.0 * (not straight(a, m)) \
                        - 10.0 * (bool(named_roots) and a not in named_roots)
                else:
                    if not (0.75 <= r <= 1.35) or not straight(a, m) or not straight(m, e):
                        continue
                    u, v = pos[cand[m]] - pos[cand[a]], pos[cand[e]] - pos[cand[m]]
                    if np.dot(u, v) < math.cos(math.radians(60)) * upper * lower:
                        continue
                    score = upper + lower
                if score > best_score:
                    best, best_score = (a, m, e), score
    if best is None:
        raise _Failure("no joints in human proportion along the chain "
                       + " > ".join(tree.names[j] for j in path))
    a, m, e = best
    how["mid"] = "names" if named_mid is not None else "geometry"
    how["end"] = "names" if named_end is not None else "geometry"
    how["root"] = "geometry"
    return (cand[a], cand[m], cand[e]), how


def _next_distinct(tree: _Tree, path: list[int], j: int) -> int | None:
    """The first joint after j on the path that is not where j is."""
    if j not in path:
        return None
    for k in path[path.index(j) + 1:]:
        if np.linalg.norm(tree.rest[k] - tree.rest[j]) > 1e-6 * max(tree.size, 1e-9):
            return k
    return None


def _hand_end(tree: _Tree, wrist: int, elbow: int) -> tuple[int | None, int | None, int | None]:
    """The joint the hand points at (the middle finger's base, or the one chain below the
    wrist), the next joint of that finger, and the thumb's first joint."""
    below = [j for j in range(len(tree.names)) if j != wrist and tree.is_descendant(j, wrist)]
    roles = {j: name_role(tree.names[j]) for j in below}
    thumb = next((j for j in below if roles[j] == "thumb"), None)
    kids = [c for c in tree.children[wrist] if tree.usable[c]]
    middle = next((j for j in below if roles[j] == "middle"), None)
    if middle is None and kids:
        if len(kids) == 1:
            middle = kids[0]
        else:
            axis = tree.rest[wrist] - tree.rest[elbow]
            middle = max(kids, key=lambda c: float(np.dot(_unit(tree.rest[c] - tree.rest[wrist]),
                                                          _unit(axis))))
    if middle is None:
        return None, None, thumb
    nxt = next((c for c in tree.children[middle] if tree.usable[c]), None)
    return middle, nxt, thumb


def _unit(v):
    n = np.linalg.norm(v)
    return v / n if n > 0 else v


def _limb_side(tree: _Tree, path: list[int]) -> str | None:
    votes = [name_side(tree.names[j]) for j in path]
    left, right = votes.count("l"), votes.count("r")
    return "l" if left > right else "r" if right > left else None


def map_skeleton(names: Sequence[str], parents: Sequence[int], rest_positions: np.ndarray,
                 bone_map: Mapping[str, str] | None = None, end_site: Sequence[bool] | None = None,
                 source: str = "") -> SkeletonMap:
    """The landmarks of a humanoid skeleton (joint names, parent indices, rest positions in
    any axes and unit). ``bone_map`` (landmark or anny bone name -> joint name) overrides."""
    tree = _Tree(names, parents, rest_positions, end_site)
    index = {n: i for i, n in reversed(list(enumerate(tree.names)))}
    user = _normalise_bone_map(bone_map or {}, index, source)
    lm: dict[str, int] = {}
    how: dict[str, str] = {}
    problems: list[str] = []
    spine_path: list[int] | None = None
    neck_path: list[int] | None = None

    def place(key, j, by):
        if key not in user and j is not None:
            lm[key] = j
            how[key] = by
    try:
        topo = _topology(tree, _extremities(tree))
    except _Failure as e:
        topo = None
        problems.append(str(e))
    if topo is not None:
        chest, pelvis = topo["chest"], topo["pelvis"]
        # Legs and arms: joints along each chain, then sides.
        limbs = {}
        for key in ("leg_a", "leg_b", "arm_a", "arm_b"):
            top = pelvis if key.startswith("leg") else chest
            path = tree.path(top, topo[key])
            leg = key.startswith("leg")
            try:
                trio, h = _limb(tree, path, "hip" if leg else "upperarm", "knee" if leg else "elbow",
                                "ankle" if leg else "wrist",
                                1.0 if leg else 1.2, stop_at_branch=not leg)
                limbs[key] = (path, trio, h)
            except _Failure as e:
                problems.append(f"{'leg' if leg else 'arm'} {tree.names[topo[key]]}: {e}")
        sides = {k: _limb_side(tree, v[0][1:]) for k, v in limbs.items()}
        head_path = tree.path(chest, topo["head_leaf"])
        head = next((j for j in head_path[1:] if name_role(tree.names[j]) == "head"), None)
        head_by = "names"
        if head is None:
            leaf = head_path[-1]
            head = tree.parents[leaf] if (tree.end_site[leaf] and len(head_path) > 2) else leaf
            head_by = "geometry"
        neck = next((j for j in head_path if name_role(tree.names[j]) == "neck"), None)
        neck_by = "names"
        if neck is None or head_path.index(neck) > head_path.index(head):
            neck = head_path[1] if head_path[1] != head else chest
            neck_by = "geometry"
        for pair in (("leg_a", "leg_b"), ("arm_a", "arm_b")):
            if any(k not in limbs for k in pair):
                continue
            s = [sides[k] for k in pair]
            if set(s) == {"l", "r"}:
                continue
            # Sides from the rest pose: up from the feet to the head, forward along the feet.
            fwd = _forward(tree, limbs, head)
            if fwd is None:
                problems.append(f"cannot tell left from right for {tree.names[topo[pair[0]]]} and "
                                f"{tree.names[topo[pair[1]]]} (no side in the names, no feet pointing forward)")
                for k in pair:
                    sides[k] = None
                continue
            up, forward = fwd
            left = np.cross(up, forward)
            top = pelvis if pair[0].startswith("leg") else chest
            d = [float(np.dot(tree.rest[limbs[k][1][0]] - tree.rest[top], left)) for k in pair]
            sides[pair[0]], sides[pair[1]] = ("l", "r") if d[0] > d[1] else ("r", "l")
            how[f"side {pair[0][:3]}"] = "geometry"
        for key, (path, (a, m, e), h) in limbs.items():
            s = sides.get(key)
            if s is None:
                continue
            if key.startswith("leg"):
                place(f"{s}_hip", a, h["root"])
                place(f"{s}_knee", m, h["mid"])
                place(f"{s}_ankle", e, h["end"])
                place(f"{s}_toe", _next_distinct(tree, path, e), "geometry")
            else:
                place(f"{s}_shoulder", a, h["root"])
                place(f"{s}_elbow", m, h["mid"])
                place(f"{s}_wrist", e, h["end"])
                collar = path[1] if path.index(a) > 1 else None
                if collar is not None and np.linalg.norm(tree.rest[collar] - tree.rest[a]) > \
                        1e-3 * max(tree.size, 1e-9):
                    place(f"{s}_collar", collar, "geometry")
        # The pelvis's rotation: the junction's, which carries the hip joints (a Biped's
        # thighs hang from its first spine joint, not from Bip01 Pelvis).
        root_rot = pelvis
        place("pelvis", pelvis, "geometry")
        place("chest", chest, "geometry")
        place("neck", neck, neck_by)
        place("head", head, head_by)
        place("head_end", _next_distinct(tree, head_path, head), "geometry")
        spine_path = tree.path(pelvis, neck) if tree.is_descendant(neck, pelvis) else None
        neck_path = tree.path(neck, head) if tree.is_descendant(head, neck) else None
    for key, j in user.items():
        lm[key] = j
        how[key] = "bone map"
    # Hands: from the wrists placed, whoever placed them.
    for s in ("l", "r"):
        if f"{s}_wrist" in lm and f"{s}_elbow" in lm:
            hand, finger, thumb = _hand_end(tree, lm[f"{s}_wrist"], lm[f"{s}_elbow"])
            if f"{s}_hand" not in user:
                for key, j in ((f"{s}_hand", hand), (f"{s}_finger", finger), (f"{s}_thumb", thumb)):
                    if key not in user:
                        lm.pop(key, None)
                        if j is not None:
                            lm[key], how[key] = j, "names" if name_role(tree.names[j]) else "geometry"
    missing = [k for k in LANDMARKS if k not in lm]
    if not missing:
        # Chains from the landmarks (a bone map may have moved them).
        if spine_path is None or any(k in user for k in ("pelvis", "neck")):
            if not tree.is_descendant(lm["neck"], lm["pelvis"]):
                problems.append(f"neck {tree.names[lm['neck']]} is not below pelvis {tree.names[lm['pelvis']]}")
                missing.append("neck")
            else:
                spine_path = tree.path(lm["pelvis"], lm["neck"])
        if neck_path is None or any(k in user for k in ("neck", "head")):
            if not tree.is_descendant(lm["head"], lm["neck"]):
                problems.append(f"head {tree.names[lm['head']]} is not below neck {tree.names[lm['neck']]}")
                missing.append("head")
            else:
                neck_path = tree.path(lm["neck"], lm["head"])
        if "pelvis" in user or topo is None:
            root_rot = lm["pelvis"]
    if missing:
        placed = set(lm.values())
        left_over = [n for j, n in enumerate(tree.names) if j not in placed and tree.usable[j]
                     and not tree.end_site[j]]
        raise SkeletonMapError(
            f"{source or 'skeleton'}: could not place {', '.join(missing)}"
            + (f" ({'; '.join(problems)})" if problems else "")
            + f"; joints left unplaced: {', '.join(left_over[:60])}"
            + (" ..." if len(left_over) > 60 else "")
            + ". Give a bone map (--bone-map map.json: {\"l_knee\": \"<joint>\", ...}; keys: "
            + ", ".join(LANDMARKS) + ")")
    out = SkeletonMap(landmarks={k: tree.names[j] for k, j in lm.items()}, how=how,
                      spine=[tree.names[j] for j in spine_path],
                      neck_chain=[tree.names[j] for j in neck_path], root=tree.names[root_rot])
    out._parents = {tree.names[j]: (tree.names[p] if p >= 0 else None) for j, p in enumerate(tree.parents)}
    return out


def _forward(tree: _Tree, limbs: dict, head: int):
    """(up, forward) of the rest pose from the feet, or None when the feet give no forward."""
    legs = [v for k, v in limbs.items() if k.startswith("leg")]
    if len(legs) != 2:
        return None
    ankles = [tree.rest[trio[2]] for _, trio, _ in legs]
    up = _unit(tree.rest[head] - 0.5 * (ankles[0] + ankles[1]))
    feet = []
    for path, (_, _, e), _ in legs:
        toe = _next_distinct(tree, path, e)
        if toe is None:
            return None
        f = tree.rest[toe] - tree.rest[e]
        f = f - np.dot(f, up) * up
        if np.linalg.norm(f) < 1e-3 * max(tree.size, 1e-9):
            return None
        feet.append(_unit(f))
    if np.dot(feet[0], feet[1]) < 0.5:
        return None
    return up, _unit(feet[0] + feet[1])


def _normalise_bone_map(bone_map: Mapping[str, str], index: Mapping[str, int], source: str) -> dict[str, int]:
    known = set(LANDMARKS) | set(OPTIONAL_LANDMARKS)
    out = {}
    for key, joint in bone_map.items():
        k = BONE_MAP_ALIASES.get(key, key)
        if k not in known:
            raise SkeletonMapError(f"bone map: unknown key {key!r} (keys: {', '.join(LANDMARKS + OPTIONAL_LANDMARKS)}"
                                ", or anny's bone names)")
        if joint not in index:
            raise SkeletonMapError(f"bone map: {key}: no joint named {joint!r} in {source or 'the skeleton'}")
        out[k] = index[joint]
    return out


def load_bone_map(path: str | os.PathLike) -> dict[str, str]:
    """A bone map from a JSON file: an object of landmark (or anny bone) -> joint name."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise ValueError(f"{path}: not a bone map ({e})") from None
    if not isinstance(data, dict) or not all(isinstance(k, str) and isinstance(v, str) for k, v in data.items()):
        raise ValueError(f"{path}: a bone map is a JSON object of landmark -> joint name")
    return data
