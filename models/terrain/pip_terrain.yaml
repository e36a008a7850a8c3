# Ground surface of the prismatic-inverted-pendulum walk (Section VIII-A, Fig. 15).
#
# A smooth height field z = h(x, y) (metres, world frame: x forward = walking
# direction, y left, z up), loaded by
# dcm_drake.builders.prismatic_inverted_pendulum.load_terrain:
#
#   h(x, y) = base + slope[0] x + slope[1] y
#             + sum over hills of  height * exp(-((x - x0)/sigma_x)^2 - ((y - y0)/sigma_y)^2)
#
# Along the walk's centre line (y = 0, x from 0 to 7.5 m) the height rises from 0 to
# +0.50 m (x = 2.4 m) and falls to -0.10 m (x = 5.2 m), as in the paper ("the surface
# height varied between plus 50 cm and minus 10 cm"). The hill's crest lies 0.5 m to
# the left of the walk, so the ground also slopes sideways (the left foot stands up
# to 7 cm higher than the right one on the hill): a genuinely 3-D surface.
# The first hill's height 0.5947964282053801 = 0.5 / exp(-(0.5/1.2)^2) puts the
# centre-line peak at exactly 0.50 m.
base: 0.0
slope: [0.0, 0.0]
hills:
  - {height: 0.5947964282053801, x0: 2.4, y0: 0.5, sigma_x: 0.8, sigma_y: 1.2}
  - {height: -0.1, x0: 5.2, y0: 0.0, sigma_x: 0.45, sigma_y: 2.0}
# Extent and grid of the triangle mesh shown in Meshcat (m).
mesh: {x_min: -1.0, x_max: 8.5, y_min: -1.25, y_max: 1.25, resolution: 0.05}
