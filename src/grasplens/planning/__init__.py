"""Power-grasp planning on incomplete point clouds (seed 002).

Candidate points scored by task and by the LS-SVM curvature model, the palm aligned with the
surface normal, a 7-DOF arm's inverse kinematics and Yoshikawa manipulability.
"""
