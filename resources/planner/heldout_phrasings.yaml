# Held-out operator phrasings (planner_diagnostics, "held-out phrasings" rows).
# Written once, 2026-12-17, as operators might type a request, before any model
# was scored on them, and NEVER used for any choice (no lexicon word, setting,
# rate or threshold was picked by looking at their accuracy). They are not read by
# the generator, the pretraining corpus or the manifest; a test keeps them free of
# any 4-word run shared with the CoralVLM grammar, the pretraining lexicon and the
# manifest texts. Case, spacing and punctuation vary as an operator's would. Each is
# paired with test-split images of its own primitive (diagnostics).
orbit:
  - Fly all around that coral so we capture it from every angle
  - can you do a lap of the colony, camera on it the whole time
  - I need the back side of this colony as well, go round it
  - Orbit it.
  - Make one complete circle, coral head in the middle
  - "Go round the colony at about a metre and keep filming"
  - WE WANT A 3D MODEL OF THAT CORAL, CIRCLE IT
  - Keep the coral centred and move around it in a ring
  - please circumnavigate the specimen
  - Do a loop of the colony for photogrammetry.
  - Rotate around the target, staying the same distance from it
  - film that colony on all sides by moving round it
patch:
  - Get really close to that white area and hold there
  - zoom right into the damaged spot and don't move
  - Stop just beside the bleached bit so we can see the detail
  - PATCH THE LESION
  - Hold the ROV a few centimetres from the pale tissue
  - can we have a close up of that blotch please
  - Nose up to the coral's surface, camera held steady
  - Hover right by the sick looking part of the coral
  - Push in tight to the scar and stay
  - I want detail of the discoloured patch, go close
  - inspect that one spot from very near
  - Park beside the coral where it is going white
survey:
  - Sweep across the seabed beside this coral along one straight track
  - do a transect over this part of the reef
  - Survey.
  - Fly over the bottom around here and record the whole area
  - We need a map of the area, go along it in one line
  - RUN A LINE ALONG THE REEF FLOOR
  - Scan the ground around the colony, not the colony itself
  - cover the zone beside the coral at constant altitude
  - Make a pass over the neighbouring corals
  - Traverse the site from one side to the other
  - Record a wide strip of the floor past this coral
  - Move steadily over the reef to chart it
top_view:
  - Get above the coral, then aim the lens straight down
  - hover over the colony, lens aimed downward
  - Let me see the top of this coral from overhead
  - TOP VIEW OF THIS COLONY
  - Rise up high so the coral is seen bird's eye
  - Hold directly above the target and film downwards
  - show the colony's outline from above
  - Position the ROV over the coral, camera vertical
  - Gaze at the plate coral from on top
  - Take a nadir shot of this colony
  - Float above it and capture its shape from overhead
  - Stay suspended over the colony, looking at its upper side
