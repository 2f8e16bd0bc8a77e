# The fixed plan vocabulary of CoralVLM/CoralPlan. Every record, prediction and
# score uses these canonical identifiers; `label` is what tables and prompts show.
# Order matters: it is the order of table rows and confusion-matrix axes.
health:
  healthy: {label: healthy}
  partial_bleaching: {label: partial bleaching}
  severe_bleaching: {label: severe bleaching}
  dead: {label: dead}
primitive:
  orbit: {label: orbit, supported: true, description: multi-angle standoff arc around the colony}
  patch: {label: patch, supported: true, description: close-range hover at a fixed standoff}
  survey: {label: survey, supported: true, description: wide-area transect along an axis}
  top_view: {label: top-view, supported: false, description: nadir station-keeping (planning only)}
view:
  oblique: {label: oblique}
  lateral: {label: lateral}
  close_up: {label: close-up}
  nadir: {label: nadir}
  wide: {label: wide}
priority:
  high: {label: high}
  medium: {label: medium}
  low: {label: low}
task_type:
  condition_assessment: {label: condition assessment}
  structure_inspection: {label: structure inspection}
  reconstruction: {label: 3D reconstruction}
  area_mapping: {label: area mapping}
source:
  synthetic: {label: synthetic}
  wild: {label: wild}
  physical_target: {label: physical target}
