"""From frame sets to skeletons: reconstruction (segment, carve), the heading a person is turned
to, the learnt joint corrections and SkeletonTracker, the one-call pipeline over a dataset."""
