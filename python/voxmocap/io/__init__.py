"""Files users exchange and the readers and writers of each: dataset folders, rig.json,
the model file, motion files (BVH, DeepMimic)."""
