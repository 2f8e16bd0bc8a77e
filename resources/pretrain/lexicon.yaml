# Lexicon and grammar of the tiny base's pretraining corpus
# (coralplan.planner.pretrain). Written for pretraining only, independently of the
# CoralVLM instruction grammar (coralplan/data/grammar.py) and of the simulator's
# operator phrasings (resources/sim/task_texts.yaml): none of their templates is
# reused here. The corpus teaches the language of underwater inspection (what is
# visible in a picture, what the four behaviours mean, how people ask for them),
# not the evaluation phrasings.
#
# Slots in templates: {name} a behaviour name, {meaning} a definition, {request}
# a way of asking, {obj} a thing to look at, {link} a connective, {ack} a pilot's
# acknowledgement. Captions use {a} (article), {health}, {form}, {noun},
# {scene}, {viewpoint}, {range}, {lesion}.

caption:
  prompt: "What does the camera show?"
  health:
    healthy: [healthy, fully pigmented, richly coloured, thriving brown]
    partial_bleaching: [partly bleached, patchily pale, pale-spotted, partially blanched]
    severe_bleaching: [severely bleached, almost white, badly blanched, bone-white]
    dead: [dead, algae-overgrown, turf-covered, lifeless grey-green]
  form:
    branching: [branching, antler-shaped, many-fingered]
    massive: [massive, dome-shaped, rounded]
    table: [table, flat-topped plate, shelf-like]
    encrusting: [encrusting, crust-like, low spreading]
    columnar: [columnar, pillar-shaped, upright columned]
  noun: [colony, coral, coral colony, specimen]
  scene:
    lone_colony: ["standing by itself on {background}", "alone on {background}", "isolated on {background}"]
    close_patch: ["seen very close", "filling most of the frame", "at arm's length"]
    reef_transect: ["among a line of other colonies on {background}", "in a crowded stretch of reef", "one of many corals along the reef"]
    table_above: ["seen from overhead", "viewed with the camera pointing down", "photographed from on top"]
  background:
    sand: [the sand, a sandy bottom, pale sediment]
    reef: [rubble, broken reef rock, a rubble field]
    pool: [the pool floor, tiles, a tiled test tank]
  # Elevation of the camera axis (degrees, negative looks down).
  viewpoint:
    above: [from directly overhead, straight down from above, in plan view]
    oblique: [at a slant, from an angle, diagonally from above]
    side: [from the side, almost level with it, at a shallow angle]
  # Camera distance to the point it looks at (metres).
  range:
    near: [at very short range, from a hand's breadth away, within half a metre]
    mid: [from about a metre, at moderate distance, from a metre or so]
    far: [from far off, from several metres, at long range]
  lesion:
    partial_bleaching: [a pale lesion is visible, one white blotch stands out, a blanched spot shows]
    severe_bleaching: [most tissue has turned white, little colour is left, white skeleton dominates]
    dead: [algal turf coats the skeleton, the surface is fuzzy with turf, no living tissue shows]
  templates:
    - "{a} {health} {form} {noun} {scene}, {viewpoint}, {range}."
    - "{Viewpoint} and {range}: {a} {form} {noun}, {health}, {scene}."
    - "The camera looks {viewpoint} {range} at {a} {health} {form} {noun} {scene}."
    - "{a} {form} {noun} {scene}; it is {health}. Taken {viewpoint}, {range}."
    - "Visible: {a} {health} {noun} of {form} shape {scene}. The camera is {range}, {viewpoint}."

text:
  # Names (and their synonyms) of the four behaviours.
  names:
    orbit: [orbit, orbit, circling pass, ring manoeuvre, loop around, circuit, circumnavigation]
    patch: [patch, patch, hover close in, station-keeping at short range, near hold, close-up hold, spot check]
    survey: [survey, survey, lawnmower run, straight-line sweep, area pass, transect, traverse]
    top_view: [top-view, top view, overhead hold, nadir hold, bird's-eye station, plan view, overhead look]
  meaning:
    orbit:
      - travel on a ring around the colony at a constant distance so that every face of it is seen
      - loop round the coral while the camera keeps pointing at its centre
      - go right the way round one colony, keeping the same spacing, to record its shape
      - circle one colony at standoff distance to collect pictures from around its whole perimeter
    patch:
      - stop very near one small spot of a colony and hold still so the camera sees fine detail
      - park a short distance from a lesion or blotch and keep the camera on it
      - hold position a few centimetres to decimetres away from one area of tissue
      - come in tight on a single spot and stay there steadily
    survey:
      - fly straight legs over a stretch of reef so that a broad strip of seafloor is recorded
      - cruise along a line across the site at a steady height to cover ground
      - sweep over a wide area, not one colony, moving in a straight line
      - pass over many colonies in a row to build a picture of the whole site
    top_view:
      - stay above the colony with the camera pointing straight down
      - hold position over the coral and look vertically at its upper surface
      - hover overhead to capture the outline of the colony from above
      - sit on top of the colony looking down, to see its plan shape
  request:
    orbit:
      - go all the way round {obj}
      - film {obj} from every direction
      - loop around {obj} and keep it centred
      - I want to see the far side of {obj} too
      - record {obj} on a circle so we can rebuild its shape
      - travel around {obj} once
      - ring {obj} with the camera
      - get every face of {obj}
    patch:
      - move in tight on the pale spot of {obj}
      - hold still right next to the lesion on {obj}
      - examine one small area of {obj} at very short range
      - park next to {obj} and watch the blotch
      - get right up to the damaged tissue
      - give me fine detail of the spot on {obj}
      - stay a hand's breadth from {obj}
    survey:
      - sweep the whole site
      - cover the stretch of reef beside {obj}
      - cruise along the reef in a line
      - record a broad strip of seafloor
      - check how many corals there are in this area
      - go over the reef next to {obj} from one end to the other
      - pass over the surrounding reef
    top_view:
      - stay over {obj} pointing the camera down
      - show me {obj} from straight above
      - get the outline of {obj} seen from on top
      - hover high over {obj} and look down
      - capture the upper surface of {obj} vertically
      - give me a plan view of {obj}
  # Composed requests (`templates.composed`): a verb phrase of the behaviour, what it is
  # aimed at and how, in several word orders, so that the words of each behaviour are
  # met in many combinations and positions, not only inside fixed sentences.
  verb:
    orbit: [circle, encircle, circumnavigate, ring, lap, go around, loop round, swing round, wheel around, make a circuit of, travel the perimeter of, revolve around]
    patch: [zoom in on, close in on, hover next to, hold beside, stop at, come up to, approach, sit next to, station near, hold tight on, edge up to, nose in to]
    survey: [sweep, scan, traverse, cross, map, transect, fly a line over, run along, cruise over, chart, pass along, strip-map]
    top_view: [hover above, look down on, hold over, float over, rise above, sit over, station above, peer down at, hang over, frame from above]
  focus:
    orbit: [the colony, the whole coral, this coral head, the specimen, our target colony, the big colony, that coral]
    patch: [the white spot, the lesion, the pale blotch, the bleached area, the blemish, one scar, the damaged bit, the discoloured tissue]
    survey: [the bottom, the seabed, the floor, the site, the reef strip, the neighbourhood, the surrounding area, the reef line, the ground nearby]
    top_view: [the colony, the crown of the coral, the top of the specimen, the flat plate, the coral head, the target]
  manner:
    orbit: [at a fixed distance, all the way, with the camera fixed on the centre, for a 3d model, so each side is filmed, keeping the same spacing, in one full loop]
    patch: [at very short range, and keep still, for fine detail, a hand's breadth away, and stay put, without drifting, for a macro shot]
    survey: [in a straight line, at a steady height, end to end, in one long leg, for a habitat map, covering the width, in parallel lines]
    top_view: [with the camera straight down, vertically, for a plan view, looking down, for the outline, from overhead, high and steady]
  obj: [the colony, this coral, that colony, the specimen, the coral head, our target, the coral here, it]
  link: ["that calls for the", "the right behaviour is the", "this means a", "so the vehicle flies a", "the answer is the", "use the"]
  ack: ["understood, flying the", "copy, starting the", "roger, doing the", "okay, this is the"]
  templates:
    definition:
      - "The {name} means: {meaning}."
      - "To fly the {name} is to {meaning}."
      - "{meaning}: that is what the {name} does."
      - "In the {name}, the vehicle will {meaning}."
      - "Why use the {name}? To {meaning}."
    request:
      - "{request}. {link} {name}."
      - "When asked to {request}, {link} {name}."
      - "{link} {name} if someone says {request}."
      - "Operator: {request}. Pilot: {ack} {name}."
      - "Request: {request}. Behaviour: {name}."
    composed:
      - "{verb} {focus} {manner}"
      - "{manner}, {verb} {focus}"
      - "could you {verb} {focus}"
      - "{focus}: {verb} it {manner}"
      - "next, {verb} {focus}, {manner}"
      - "pilot, {verb} {focus} now"
      - "{verb} {focus}. {link} {name}"
      - "{name} wanted: {verb} {focus} {manner}"
      - "we should {verb} {focus} {manner}"
      - "{verb} {focus}"
    other_slots:
      - "A {slot_word} view is called {view_name}."
      - "The priority is {priority_name} when {priority_reason}."
      - "The job is {task_name}: {task_reason}."
  views:
    oblique: [slanted, angled]
    lateral: [side-on, level]
    close_up: [very near, macro]
    nadir: [straight-down, vertical]
    wide: [broad, far-reaching]
  priority_reason:
    high: [tissue is bleaching now, the damage is spreading, we must act today]
    medium: [it is a normal check, nothing looks alarming yet]
    low: [the coral is stable, it can wait, nothing has changed]
  task_reason:
    condition_assessment: [we judge the health of the tissue, we look for bleaching or disease]
    structure_inspection: [we check the shape and the skeleton, we look for breakage]
    reconstruction: [we build a three-dimensional model, we need overlapping pictures for 3D]
    area_mapping: [we chart the whole site, we make a habitat map]
  # Surface variation applied to every text document and caption.
  case: {lower: 0.2, sentence: 0.6, upper: 0.1, title: 0.1}
  end_punctuation: {".": 0.55, "!": 0.1, "?": 0.05, "": 0.2, "...": 0.1}
