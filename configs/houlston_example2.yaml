# Houlston, Garvey & Popov, numerical example 2 (section 6): a rotor with two discs,
# Guyan-reduced, rate-penalised LQR against LQR on the eq.-(7) cost.
#
# The paper's figure 5 (dimensions) is not in the text; what it does say is kept:
# a 30 mm steel shaft in 10 mm elements (4 DOF per node), two 150 mm aluminium discs
# ("Out 1", "Out 2"), displacements held at bearings 1 and 2, control forces at one
# station, Q = I except the disc DOFs x100, R = 1e2 I, S = 1e-2 I, and an initial
# velocity of 10 m/s (the rotor "dropped"). Chosen here, and stated:
# - a 400 mm shaft, bearings (rigid) at 50 and 350 mm, discs 20 mm thick with a 30 mm
#   bore at 150 and 300 mm, the force actuator at 100 mm (off the mid-span node of the
#   antisymmetric modes, so every mode can be reached);
# - masters: the displacements (x, y) at the actuator, the discs and two stations between
#   them (10 DOF, 20 states); tilt masters would add disc-wobble modes near 30 kHz that
#   no 10 mm-element model resolves;
# - modal damping 0.002 (steel): without any damping the full model's undamped modes are
#   destabilised by both designs (spillover of the Guyan-model feedback);
# - the rotor at standstill (the paper gives no speed), and the drop vertical (y only:
#   the two planes are uncoupled at standstill, so x stays at rest).
name: houlston_example2
rotor:
  beam: timoshenko
  shaft:
    - {length: 0.400, diameter: 0.030, elements: 40, material: steel}
  discs:
    - {at: 0.150, diameter: 0.150, bore: 0.030, thickness: 0.020, material: aluminium}
    - {at: 0.300, diameter: 0.150, bore: 0.030, thickness: 0.020, material: aluminium}
  supports:
    - {at: 0.050, type: rigid}
    - {at: 0.350, type: rigid}
  actuators:
    - {name: F, at: 0.100}
  sensors:
    - {name: out1, at: 0.150}
    - {name: out2, at: 0.300}
  damping: {modal: 0.002}
analysis:
  speeds_rpm: [0, 10000, 20000, 30000]
  modes: 8
reduce:
  method: guyan
  masters:               # the displacements at the actuator, the discs and between them
    - {at: 0.100, dofs: [x, y]}
    - {at: 0.150, dofs: [x, y]}
    - {at: 0.200, dofs: [x, y]}
    - {at: 0.250, dofs: [x, y]}
    - {at: 0.300, dofs: [x, y]}
  error_up_to_hz: 1000
weights:
  Q: {diagonal: 1, scale_at: [{at: 0.150, factor: 100}, {at: 0.300, factor: 100}]}
  R: 1.0e2
  S: 1.0e-2
controller:
  type: lqr_rate
  compare: [lqr]
simulate:
  initial: {velocity: {y: 10.0}}
  t_end: 1.0
  dt: 1.0e-4             # J_sim + tail within 3e-5 of J (the quadrature check)
