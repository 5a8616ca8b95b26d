# A short night for the graph (docs/night.md, "In the graph"): three fields a few degrees
# apart near the meridian at Xinglong, 4 s exposures, the mount parked near the first.
#   python examples/tcs_night.py config/nights/short.yaml --print-launch
site: xinglong
start_utc: '2026-12-21T11:00:00'
az_wrap_deg: [-270.0, 270.0]
alt_range_deg: [20.0, 89.0]
park_deg: [145.0, 48.0]
settle_s: 1.0
fields:
  - {name: S1, ra_deg: 35.28, dec_deg: 5.0, exposure_s: 4}
  - {name: S2, ra_deg: 37.0, dec_deg: 6.5, exposure_s: 4}
  - {name: S3, ra_deg: 34.0, dec_deg: 8.0, exposure_s: 4}
