"""The household room and what is in it: layouts, the object catalog, assets and props, the
ManiSkill env (``household``) and its gymnasium ids and placeholders (``ids``,
``registration``). Importing the package imports none of its modules, so ``import
llftc_bench`` (which needs ``registration`` only) stays free of ManiSkill, SAPIEN and torch.
"""
