"""Training the model: voxel labels from true joints, the body-part forest, the joint
corrections fitted after it, and how well the propagated labels agree with the mesh's."""
