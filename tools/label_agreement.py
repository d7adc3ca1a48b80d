"""Agreement of the propagative voxel labels with the studio's mesh-derived labels.

    python tools/label_agreement.py DATASET [--frame-step 5] [--max-frames 60]
"""

import argparse

from voxmocap.io.dataset import Dataset
from voxmocap.training.label_agreement import label_agreement
from voxmocap.skeleton import PART_NAMES

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("dataset")
    parser.add_argument("--frame-step", type=int, default=5)
    parser.add_argument("--max-frames", type=int, default=60)
    args = parser.parse_args()
    r = label_agreement(Dataset(args.dataset), args.frame_step, args.max_frames)
    print(f"{r['frames']} frames, {r['surface_voxels']} surface voxels seen by a sensor")
    print(f"propagated labels agree with the mesh labels on {100 * r['agreement']:.1f}% of them")
    for part, share in sorted(r["per_part"].items()):
        print(f"  {PART_NAMES[part]:<18} {100 * share:5.1f}%")
