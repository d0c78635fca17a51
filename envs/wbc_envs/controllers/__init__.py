"""The whole-body controllers of the environments: :mod:`.reach` (a fixed-base arm's hand over
its posture, with collision avoidance) and :mod:`.stance` (a legged robot standing on its feet,
floating-base inverse dynamics with contact forces)."""
