# Fixed synonym map of the CoralPlan output parser (paper, "Output Parsing and
# Reference Adaptation"). Released with the workflow and never learned.
#
# Matching rule (coralplan.planner.parser.normalise_token): the raw text is
# lower-cased, every run of characters other than letters and digits becomes a
# single space, and the ends are stripped ("Top-View" -> "top view"). The
# result is looked up below; the canonical identifier and its vocabulary label
# (resources/vocab.yaml) always match themselves. A value that is not listed
# is unknown: the field counts as not recovered and is never guessed at. In
# particular an unsupported or unknown primitive is never remapped to a
# supported one.
keys:
  # Alternative spellings of the four slot names (JSON keys and regex labels).
  primitive: [primitive, inspection primitive, skill, observation primitive, primitive type]
  view: [view, viewpoint, view type, camera view]
  priority: [priority, urgency, priority level]
  task_type: [task type, tasktype, task, task category]
values:
  primitive:
    orbit: [orbit, orbiting, circle, circling, multi angle, multi angle orbit, arc]
    patch: [patch, hover, close range hover, patch hover, patch inspection]
    survey: [survey, transect, wide area survey, lawnmower, area survey]
    top_view: [top view, topview, top down, top down view, nadir view, overhead]
  view:
    oblique: [oblique, angled, oblique view]
    lateral: [lateral, side, side view, lateral view]
    close_up: [close up, closeup, close, close up view, macro]
    nadir: [nadir, top down, overhead, nadir view]
    wide: [wide, wide angle, wide view, panoramic]
  priority:
    high: [high, urgent, high priority]
    medium: [medium, moderate, normal, medium priority]
    low: [low, low priority, routine]
  task_type:
    condition_assessment: [condition assessment, health assessment, condition, assessment]
    structure_inspection: [structure inspection, structural inspection, structure, inspection]
    reconstruction: [reconstruction, 3d reconstruction, 3d model, 3d modelling, 3d modeling]
    area_mapping: [area mapping, mapping, area map, map]
