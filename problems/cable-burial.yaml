# Cable burial: a 10 mm cable along a 2.1 m curved route under 10 mm of cover, on Toyoura sand, by the
# K10 mini's rear-right wheel. The route bends left, then right: the spoil goes on the outside of each bend
# (pile_side: outside), right of the route up to half-way between the bends, left beyond. Per stretch, dig
# passes (one-side trench) until the floor is 20 mm deep everywhere; a lay step that records the cable's
# top; then a backfill pass along each stretch's spoil ridge that pushes it back over the cable, no wheel
# ever over the cable's corridor (on the inside of a bend the wheel a wheelbase ahead of the trenching one
# would cut across the route: docs/multipass.md). The second stretch's dig passes start with a lead back
# through the first stretch's trench and spoil (1.28 m): routes.max_lead 1.6. Transits between passes
# (OMPL) keep clear of a block between the start and the route and of a post beyond the route's east end.
# (15 mm of cover is out of reach in this model: the floor saturates near 22 mm, measured in docs/multipass.md.)
name: cable-burial
task: cable_burial
soil: toyoura
rover: k10-mini
trenching_wheel: rear-right
site:
  x_range: [-1.2, 3.3]
  y_range: [-0.7, 0.9]
  spacing: 0.01
  circles: [[3.0, 0.4, 0.1]]
  polygons: [[[-0.55, 0.5], [-0.35, 0.5], [-0.35, 0.8], [-0.55, 0.8]]]
start: {x: -0.95, y: 0.65, heading_deg: 0}
cable:
  route: [[0.0, 0.0], [0.7, 0.0], [1.3, 0.12], [2.0, 0.12]]
  diameter: 0.01
  cover: 0.010
  pile_side: outside
  depth_margin: 0.0
limits: {dig_passes: 6, backfill_passes: 6}
constraints: {traction_margin: 0.1}
routes: {max_checks: 300000, max_lead: 1.6}
