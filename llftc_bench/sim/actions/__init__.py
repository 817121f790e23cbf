"""The verbs as an interface: the action vocabulary, the episode contract every verb step
goes through, and the verbs as a gymnasium action space. Importing the package imports none
of its modules (``vocabulary`` is read without ManiSkill).
"""
