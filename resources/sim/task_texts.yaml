# Manifest task text of the simulated (and paired hardware) episodes, one per
# reference primitive. The planner reads this text with the current on-board
# frame; the reference primitive itself is never shown to it. `unlabelled` is
# the text of the recordings outside the factorial design (no task label).
orbit: Inspect this coral colony from multiple sides to assess its overall structure.
patch: Take a close look at the surface of this colony to check its condition.
survey: Map the reef area near this colony with a wide transect.
unlabelled: Inspect the coral in front of the vehicle.
