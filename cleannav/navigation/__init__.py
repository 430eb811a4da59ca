"""The scripted navigation stack, one contract (`contract`): the robot's own map (`own_map`), the reflexes
(`reflexes`), the frontier explorer (`explorer`), the map guard (`guard`), the reflex sets by name (`registry`), the
grid planners (`own_map`'s on what the robot saw, `planner`'s on the world the oracle knows) and one path follower
(`motion`). It imports no stage above it: evaluation, training and the demo build on it."""
