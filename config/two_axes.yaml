# Both axes of the alt-azimuth mount, each its own loop in the same three nodes
# (lamost-mount-launch --config config/two_axes.yaml; lamost-mount-sim the same).
# Shared values as in default.yaml; per-axis values under the axis name. The altitude axis carries less of the tube's inertia and wind and the
# torque of a residual unbalance, m*g*r*cos(alt).
'/**':
  ros__parameters:
    axes: azimuth,altitude
    altitude:
      J_load: 150000.0
plant:
  ros__parameters:
    altitude:
      wind_constant_torque: 100.0
      wind_gust_amplitude: 150.0
      altitude_unbalance_nm: 500.0
controller:
  ros__parameters:
    reference: star
    star_target: Capella
    star_start_utc: '2026-12-16T13:00:00'
