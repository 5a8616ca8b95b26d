"""The sky the mount tracks: sites, a small star catalogue, az/alt tracks from
astropy (offline) and their smooth interpolation for the servo loop."""
