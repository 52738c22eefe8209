"""Point clouds of an object on a table, as a robot's camera sees them (seed 002).

Reading clouds, depth images and stereo pairs; the table plane, the object's cluster and its
minimum-area footprint rectangle; normals and curvature by local PCA; region growing into smooth
regions. Plain numpy arrays in metres, in the cloud's own frame.
"""
