# Keyword-rule reference of Table I ("Single-modality and shortcut controls").
# It reads only the instruction, never the image, and was written from the
# primitive definitions of the paper (Inspection Primitives), not tuned on any
# split. Matching (coralplan.planner.controls.keyword_plan): the instruction is
# normalised like parser values (lower case, non-alphanumerics -> one space)
# and padded with spaces; a keyword matches when " keyword " (also normalised)
# is a substring. Rules are tried in order; the first primitive with a match
# wins. With no match the `default` plan is returned. Bare prepositions such
# as "around" are deliberately not keywords ("the reef area around this colony").
#
# Only the primitive is a keyword decision; the other three slots are a fixed
# per-primitive default so the answer is a complete, parseable plan (Table I
# reports only primitive accuracy for this reference, as the paper does).
rules:
  - primitive: orbit
    keywords: [multiple sides, all sides, every side, several sides, different angles,
               multiple angles, multi angle, orbit, circle, 3d, reconstruct,
               reconstruction, all around, 360]
  - primitive: top_view
    keywords: [from above, top view, top down, overhead, nadir, bird s eye, directly above,
               plan view, look down]
  - primitive: patch
    keywords: [close look, closer, close up, close, detail, details, hover, patch, zoom,
               surface, up close, examine]
  - primitive: survey
    keywords: [survey, transect, map, mapping, area, along, wide, extent, section, sweep,
               lawnmower, track]
plans:
  orbit: {view: oblique, priority: medium, task_type: reconstruction}
  patch: {view: close_up, priority: high, task_type: condition_assessment}
  survey: {view: wide, priority: medium, task_type: area_mapping}
  top_view: {view: nadir, priority: medium, task_type: area_mapping}
default: survey
