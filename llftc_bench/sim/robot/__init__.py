"""Fetch and how it moves: the robot, its PhysX drives, the navigation and grasp backends
(named in ``backends``), the verb executor and the undo of a failed verb. Importing the
package imports none of its modules (``backends`` is read by config validation without SAPIEN).
"""
