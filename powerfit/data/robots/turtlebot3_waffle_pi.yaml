# TurtleBot3 Waffle Pi.
#
# Sources: wheel radius 0.033 m and separation 0.287 m from ROBOTIS-GIT/turtlebot3
# (turtlebot3_bringup/param/humble/waffle_pi.yaml); mass 1.8 kg, top speed 0.26 m/s and
# 1.82 rad/s, LiPo 11.1 V 1800 mAh (19.98 Wh) from the ROBOTIS e-Manual's specifications.
# Its footprint (281 x 306 mm) gives the circumscribed radius. The motor, drivetrain and
# electronics sections take the Burger's values (XL430 servos, OpenCR): they are the
# Burger's calibrated design targets, not measurements of a Waffle Pi.
name: turtlebot3_waffle_pi
geometry:
  wheel_radius_m: 0.033
  wheel_separation_m: 0.287
  robot_radius_m: 0.208
  mass_kg: 1.8
  yaw_inertia_kgm2: 0.025
limits:
  v_max_mps: 0.26
  omega_max_radps: 1.82
battery:
  chemistry: lipo
  cells_series: 3
  capacity_ah: 1.8
  cutoff_v: 10.5
provenance:
  geometry: {basis: published, source: "ROBOTIS turtlebot3 waffle_pi.yaml and e-Manual"}
  limits: {basis: published, source: "ROBOTIS e-Manual specifications"}
  motor: {basis: borrowed, source: "the Burger's (the same XL430 servos), not measured on a Waffle Pi"}
  drivetrain: {basis: borrowed, source: "the Burger's, not measured on a Waffle Pi (it is 1.8 kg against 1.1)"}
  electronics: {basis: borrowed, source: "the Burger's loads (a Waffle Pi carries a camera besides)"}
  battery: {basis: published, source: "ROBOTIS 3S LiPo 11.1 V 1800 mAh"}
  sensors: {basis: borrowed, source: "the Burger's"}
  firmware: {basis: published, source: "ROBOTIS OpenCR firmware and turtlebot3_node"}
