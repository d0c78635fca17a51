"""The environments, one module each: :mod:`.panda_reach` (``wbc/PandaReach-v0``) and
:mod:`.g1_stand` (``wbc/G1Stand-v0``)."""
