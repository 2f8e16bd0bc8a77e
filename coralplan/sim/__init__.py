"""MuJoCo pool simulation: scene, vehicle, mapper, episodes and their frozen logs."""
