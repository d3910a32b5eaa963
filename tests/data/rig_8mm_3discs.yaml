# A small flexible-shaft AMB test rig of the kind of issue 11: an 8 mm steel shaft with
# three discs between two radial magnetic bearings, sensors of 1 V/m (the signals are
# the gaps in metres), coil currents in amperes, nearly undamped shaft modes.
# Chosen and stated (not a published machine): shaft 0.56 m long, discs of 76 mm x
# 25 mm steel (0.89 kg each) at 0.16, 0.28 and 0.40 m; bearings at 0.04 and 0.52 m with
# a bias force of 15 N per magnet, a 0.5 mm air gap and 1 A bias current
# (k_i = 4 p0/i0 = 60 N/A, k_s = -4 p0/h0 = -1.2e5 N/m); structural damping only
# (zeta = 3e-5 on every elastic mode); the design plant is the rigid modes and the first
# bending modes.
name: rig_8mm_3discs
rotor:
  beam: timoshenko
  planar: true
  shaft: [{length: 0.56, diameter: 0.008, elements: 28, material: steel}]
  discs:
    - {at: 0.16, diameter: 0.076, thickness: 0.025, material: steel}
    - {at: 0.28, diameter: 0.076, thickness: 0.025, material: steel}
    - {at: 0.40, diameter: 0.076, thickness: 0.025, material: steel}
  bearings:
    - {name: A, at: 0.04, bias: {force: 15.0, gap: 0.5e-3, current: 1.0}}
    - {name: B, at: 0.52, bias: {force: 15.0, gap: 0.5e-3, current: 1.0}}
  sensors: [{name: A, at: 0.04, gain: 1.0}, {name: B, at: 0.52, gain: 1.0}]
  damping: {modal: 3.0e-5}
  speed_rpm: 0
analysis: {speeds_rpm: [0], modes: 6}
reduce: {method: modal, modes: 4}
weights: {bandwidth_hz: 20, sensitivity_peak: 2, max_current_a: 1.0, roll_off_hz: 200}
scaling: machine
controller: {type: hinf, method: lmi}
