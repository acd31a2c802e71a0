"""From a field to a flyable mission (`windscout plan` and `windscout score`).

A field drawn in a GIS (GeoJSON, lat/lon) becomes a local metric frame (`field`), the forecast
"6@250" a wind vector in it (`wind`), the survey a lawnmower at the cheapest heading and start
(`sweep`), split into sorties that each come home with the reserve (`sorties`), and files that
QGroundControl, MAVLink tools and GIS open (`export`); `read` brings .plan and .waypoints files
back, from windscout or any other planner, `score` predicts what they cost, and `plan` ties
it together for the CLI (the mission folder written all at once).

Frame: x east, y north, metres, on an azimuthal equidistant projection centred on the field;
z is the altitude above home (m). Energies in Wh, from `VehicleProfile.energy_wh`.
"""
