# The magnetic-bearing test rig of the Federal University of Uberlândia (UFU, LMEst,
# Brazil): a flexible horizontal rotor, 646 mm long, on two radial heteropolar AMBs
# (8 poles, pole axes at 22.5° from the force axes), the force and sensor axes at 45° from
# the vertical (the common mounting: both axes carry the weight).
#
# Source of every number below unless marked ASSUMED:
#   ROSS (petrobras/ross), ross/bearings/magnetic/amb_models.py,
#   rotor_example_amb_complex_controllers (commit 43652feb0cb465c3c0f916b9a537fc8b1a9bc039);
#   its sibling ross/rotor_assembly.py rotor_amb_example says "Details of the model can be
#   found at doi.org/10.14393/ufu.di.2015.186" (the UFU master's thesis behind the model).
#   - Shaft: 52 Timoshenko elements at ROSS's node positions (rounded to 0.1 mm, as ROSS
#     rounds them), solid, steel E = 190 GPa, rho = 7850 kg/m^3, nu = 0.30.
#   - Central disc: three steel rings, bore 54 mm, outer 120 mm, 4 + 7 + 14 mm wide, at
#     nodes 27-29 (358-370.5 mm) on the 54 mm hub.
#   - Rotor laminations: 2 x 8 rings of M12 steel (rho = 7700 kg/m^3), bore 34.8 mm, outer
#     49.8 mm, 5.7-8.8 mm wide, at nodes 6-13 and 43-50.
#   - Bearings at nodes 12 (153.0 mm) and 43 (566.9 mm): N = 138 turns, pole area
#     470.3 mm^2, nominal gap 0.432 mm, bias 1.0 A, pole angle 0.392 rad. ambctl's
#     p0 = mu0 N^2 A i0^2 cos(alpha)/(4 h0^2) = 13.93 N gives k_i = 4 p0/i0 = 55.73 N/A and
#     k_s = -4 p0/h0 = -1.290e5 N/m, the same formulas as ROSS's MagneticBearingElement
#     (Schweitzer & Maslen, p. 343).
#   - Damping: Rayleigh, alpha = 2.5 1/s and beta = 1e-4 s, as ROSS's shaft elements in
#     this (complex-controllers) variant: zeta = alpha/(2 w) + beta w/2, about 3.4 % at
#     the first bending mode (102 Hz), 13 % at the second (400 Hz), 31 % at 1 kHz. ambctl
#     applies it to the whole structure (ROSS: to the shaft elements only). The other
#     variant in the same file (rotor_example_amb_general_controllers) has alpha only
#     (0.2 % at 102 Hz, 0.05 % at 400 Hz): with it, in the first attempts, H-infinity
#     lost the 400 Hz mode already in the continuous loop (spillover) and the default PID
#     the 770 Hz mode in the sampled loop (the delay): the design below depends on that
#     damping (see the README recipe).
#   - Rotor mass 5.94 kg (ROSS); first free-free bending mode 104.2 Hz (ROSS), the FE model
#     here matches ROSS's frequencies (tests/test_rig_ufu_amb.py,
#     tests/reference/ross_ufu_amb.json).
# ASSUMED (not in the source):
#   - The sensors are collocated with the bearings (ROSS's model measures at the bearing
#     nodes) and mounted in the bearings' axes, at 45°; gain 7874 V/m (200 mV/mil, the
#     usual eddy-current proximity probe; ROSS uses 1 V/m).
#   - Amplifier: i_max = 2 A = 2 i0 (each coil 0..2 i0, the control current swings
#     +-1 A); L = mu0 N^2 A cos(alpha)/(2 h0) = 2 p0 h0/i0^2 = 12.0 mH (air gaps only);
#     R = 1 ohm; bus 48 V (large-signal bandwidth V/(2 pi L 1 A) = 630 Hz).
#   - Backup bearings with 0.1 mm radial clearance (a quarter of the gap). The left
#     bearing carries 59 % of the 58.2 N weight (34 N); from rest at -0.1 mm its magnets
#     can pull at most 4 p0/(1 + c/h0)^2 = 36.7 N (nonlinear), so more clearance would not
#     lift; the linearised model the simulation runs gives k_i 1 A - |k_s| c = 42.8 N.
#   - DSP: 10 kHz, Tustin, one sample of computation delay.
#   - Speeds to 4800 rpm (500 rad/s, the speed of ROSS's AMB time-response example),
#     21 % below the first bending mode (102 Hz = 6130 rpm on the bearings' negative
#     stiffness). At 6000 rpm (tried first) the H-infinity loop's G2.5 unbalance
#     response was 81 um, at the bending critical.
# The rig's own controllers in ROSS (PI + lead-lag + notch transfer functions c_13, c_24)
# are given in ROSS's units (k_amp = k_sense = 1, a gain of order 1e-4) that cannot be
# mapped to amperes per metre without the thesis, so the PID below is ambctl's tuning rule
# on the published k_i, k_s, and the main controller is H-infinity from requirements.
name: ufu_amb_rig
rotor:
  beam: timoshenko
  materials:
    ufu_steel: {E: 1.9e11, rho: 7850, nu: 0.30}
    m12: {E: 2.0e11, rho: 7700, nu: 0.31}
  shaft:                       # one element per entry, at ROSS's nodes; material ufu_steel
    - {length: 0.0120, diameter: 0.00635, material: ufu_steel}   # element 0, nodes 0.0000-0.0120
    - {length: 0.0200, diameter: 0.03200, material: ufu_steel}   # element 1, nodes 0.0120-0.0320
    - {length: 0.0200, diameter: 0.03200, material: ufu_steel}   # element 2, nodes 0.0320-0.0520
    - {length: 0.0200, diameter: 0.03200, material: ufu_steel}   # element 3, nodes 0.0520-0.0720
    - {length: 0.0200, diameter: 0.03200, material: ufu_steel}   # element 4, nodes 0.0720-0.0920
    - {length: 0.0200, diameter: 0.03480, material: ufu_steel}   # element 5, nodes 0.0920-0.1120
    - {length: 0.0088, diameter: 0.03480, material: ufu_steel}   # element 6, nodes 0.1120-0.1208
    - {length: 0.0064, diameter: 0.03480, material: ufu_steel}   # element 7, nodes 0.1208-0.1272
    - {length: 0.0076, diameter: 0.03480, material: ufu_steel}   # element 8, nodes 0.1272-0.1348
    - {length: 0.0057, diameter: 0.03480, material: ufu_steel}   # element 9, nodes 0.1348-0.1405
    - {length: 0.0064, diameter: 0.03480, material: ufu_steel}   # element 10, nodes 0.1405-0.1469
    - {length: 0.0061, diameter: 0.03480, material: ufu_steel}   # element 11, nodes 0.1469-0.1530
    - {length: 0.0062, diameter: 0.03480, material: ufu_steel}   # element 12, nodes 0.1530-0.1592
    - {length: 0.0061, diameter: 0.03480, material: ufu_steel}   # element 13, nodes 0.1592-0.1653
    - {length: 0.0151, diameter: 0.04990, material: ufu_steel}   # element 14, nodes 0.1653-0.1804
    - {length: 0.0101, diameter: 0.04990, material: ufu_steel}   # element 15, nodes 0.1804-0.1905
    - {length: 0.0158, diameter: 0.01905, material: ufu_steel}   # element 16, nodes 0.1905-0.2063
    - {length: 0.0158, diameter: 0.01905, material: ufu_steel}   # element 17, nodes 0.2063-0.2221
    - {length: 0.0158, diameter: 0.01905, material: ufu_steel}   # element 18, nodes 0.2221-0.2379
    - {length: 0.0158, diameter: 0.01905, material: ufu_steel}   # element 19, nodes 0.2379-0.2537
    - {length: 0.0158, diameter: 0.01905, material: ufu_steel}   # element 20, nodes 0.2537-0.2695
    - {length: 0.0158, diameter: 0.01905, material: ufu_steel}   # element 21, nodes 0.2695-0.2853
    - {length: 0.0158, diameter: 0.01905, material: ufu_steel}   # element 22, nodes 0.2853-0.3011
    - {length: 0.0158, diameter: 0.01905, material: ufu_steel}   # element 23, nodes 0.3011-0.3169
    - {length: 0.0074, diameter: 0.01905, material: ufu_steel}   # element 24, nodes 0.3169-0.3243
    - {length: 0.0120, diameter: 0.01905, material: ufu_steel}   # element 25, nodes 0.3243-0.3363
    - {length: 0.0217, diameter: 0.01905, material: ufu_steel}   # element 26, nodes 0.3363-0.3580
    - {length: 0.0060, diameter: 0.05400, material: ufu_steel}   # element 27, nodes 0.3580-0.3640
    - {length: 0.0065, diameter: 0.05400, material: ufu_steel}   # element 28, nodes 0.3640-0.3705
    - {length: 0.0120, diameter: 0.01905, material: ufu_steel}   # element 29, nodes 0.3705-0.3825
    - {length: 0.0161, diameter: 0.01905, material: ufu_steel}   # element 30, nodes 0.3825-0.3986
    - {length: 0.0161, diameter: 0.01905, material: ufu_steel}   # element 31, nodes 0.3986-0.4147
    - {length: 0.0161, diameter: 0.01905, material: ufu_steel}   # element 32, nodes 0.4147-0.4308
    - {length: 0.0161, diameter: 0.01905, material: ufu_steel}   # element 33, nodes 0.4308-0.4469
    - {length: 0.0161, diameter: 0.01905, material: ufu_steel}   # element 34, nodes 0.4469-0.4630
    - {length: 0.0161, diameter: 0.01905, material: ufu_steel}   # element 35, nodes 0.4630-0.4791
    - {length: 0.0161, diameter: 0.01905, material: ufu_steel}   # element 36, nodes 0.4791-0.4952
    - {length: 0.0161, diameter: 0.01905, material: ufu_steel}   # element 37, nodes 0.4952-0.5113
    - {length: 0.0161, diameter: 0.01905, material: ufu_steel}   # element 38, nodes 0.5113-0.5274
    - {length: 0.0082, diameter: 0.01905, material: ufu_steel}   # element 39, nodes 0.5274-0.5356
    - {length: 0.0101, diameter: 0.04990, material: ufu_steel}   # element 40, nodes 0.5356-0.5457
    - {length: 0.0150, diameter: 0.04990, material: ufu_steel}   # element 41, nodes 0.5457-0.5607
    - {length: 0.0062, diameter: 0.03480, material: ufu_steel}   # element 42, nodes 0.5607-0.5669
    - {length: 0.0062, diameter: 0.03480, material: ufu_steel}   # element 43, nodes 0.5669-0.5731
    - {length: 0.0061, diameter: 0.03480, material: ufu_steel}   # element 44, nodes 0.5731-0.5792
    - {length: 0.0064, diameter: 0.03480, material: ufu_steel}   # element 45, nodes 0.5792-0.5856
    - {length: 0.0057, diameter: 0.03480, material: ufu_steel}   # element 46, nodes 0.5856-0.5913
    - {length: 0.0076, diameter: 0.03480, material: ufu_steel}   # element 47, nodes 0.5913-0.5989
    - {length: 0.0064, diameter: 0.03480, material: ufu_steel}   # element 48, nodes 0.5989-0.6053
    - {length: 0.0088, diameter: 0.03480, material: ufu_steel}   # element 49, nodes 0.6053-0.6141
    - {length: 0.0200, diameter: 0.03480, material: ufu_steel}   # element 50, nodes 0.6141-0.6341
    - {length: 0.0120, diameter: 0.00635, material: ufu_steel}   # element 51, nodes 0.6341-0.6461
  discs:                       # the central disc (3 rings), then the laminations
    - {at: 0.3580, diameter: 0.12, bore: 0.054, thickness: 0.004, material: ufu_steel}
    - {at: 0.3640, diameter: 0.12, bore: 0.054, thickness: 0.007, material: ufu_steel}
    - {at: 0.3705, diameter: 0.12, bore: 0.054, thickness: 0.014, material: ufu_steel}
    - {at: 0.1120, diameter: 0.0498, bore: 0.0348, thickness: 0.0088, material: m12}
    - {at: 0.1208, diameter: 0.0498, bore: 0.0348, thickness: 0.0064, material: m12}
    - {at: 0.1272, diameter: 0.0498, bore: 0.0348, thickness: 0.0075, material: m12}
    - {at: 0.1348, diameter: 0.0498, bore: 0.0348, thickness: 0.0057, material: m12}
    - {at: 0.1405, diameter: 0.0498, bore: 0.0348, thickness: 0.0064, material: m12}
    - {at: 0.1469, diameter: 0.0498, bore: 0.0348, thickness: 0.0061, material: m12}
    - {at: 0.1530, diameter: 0.0498, bore: 0.0348, thickness: 0.0062, material: m12}
    - {at: 0.1592, diameter: 0.0498, bore: 0.0348, thickness: 0.0062, material: m12}
    - {at: 0.5669, diameter: 0.0498, bore: 0.0348, thickness: 0.0062, material: m12}
    - {at: 0.5731, diameter: 0.0498, bore: 0.0348, thickness: 0.0062, material: m12}
    - {at: 0.5792, diameter: 0.0498, bore: 0.0348, thickness: 0.0061, material: m12}
    - {at: 0.5856, diameter: 0.0498, bore: 0.0348, thickness: 0.0064, material: m12}
    - {at: 0.5913, diameter: 0.0498, bore: 0.0348, thickness: 0.0057, material: m12}
    - {at: 0.5989, diameter: 0.0498, bore: 0.0348, thickness: 0.0075, material: m12}
    - {at: 0.6053, diameter: 0.0498, bore: 0.0348, thickness: 0.0064, material: m12}
    - {at: 0.6141, diameter: 0.0498, bore: 0.0348, thickness: 0.0088, material: m12}
  # bearings and sensors at 45°: signals i_left_u, i_left_v, y_left_u, ... (README,
  # "Rotated axes"); the weight acts on both axes
  bearings:
    - name: left
      at: 0.153
      bias: {turns: 138, pole_area: 470.3e-6, pole_angle: 0.392, gap: 0.432e-3, current: 1.0}
      axis_angle_deg: 45
      amplifier: {i_max: 2.0, inductance: 0.012, resistance: 1.0, voltage: 48.0}
      backup_clearance: 0.1e-3
    - name: right
      at: 0.5669
      bias: {turns: 138, pole_area: 470.3e-6, pole_angle: 0.392, gap: 0.432e-3, current: 1.0}
      axis_angle_deg: 45
      amplifier: {i_max: 2.0, inductance: 0.012, resistance: 1.0, voltage: 48.0}
      backup_clearance: 0.1e-3
  sensors:
    - {name: left, at: 0.153, gain: 7874.0, axis_angle_deg: 45}
    - {name: right, at: 0.5669, gain: 7874.0, axis_angle_deg: 45}
  damping: {rayleigh: {alpha: 2.5, beta: 1.0e-4}}   # ROSS's shaft elements (see above)
  speed_rpm: 2400              # design speed: the middle of the range (gyroscopics)
analysis:
  speeds_rpm: [0, 1200, 2400, 3600, 4800]
  modes: 8
  unbalance:                   # ISO 1940 G2.5 at 4800 rpm on the central disc:
    # e Omega = 2.5 mm/s, Omega = 502.7 rad/s: e = 4.97 um; m e = 5.94 kg x 4.97 um
    unbalances: [{at: 0.364, mass_eccentricity: 2.95e-5}]
    max_rpm: 4800
    points: 61
reduce:
  method: modal                # the four rigid modes (unstable: k_s) and the first
  modes: 6                     # bending pair (102 Hz), which the loop's crossover nears
weights:                       # requirements on the machine-scaled plant (README recipe)
  bandwidth_hz: 80             # twice the fastest unstable pole, 250 1/s = 39.8 Hz
  sensitivity_peak: 2
  max_current_a: 1.0           # the amplifier's swing min(i_max - i0, i0) = 1 A
  # roll_off_hz: default 10 x bandwidth = 800 Hz (300 Hz, below the second bending
  # mode at 400 Hz, raised gamma to 4.1 and lost the loop at 6000 rpm)
scaling: machine               # currents by 1 A, displacements by the 0.432 mm gap
controller:
  type: hinf
  compare: [pid]               # ambctl's PID tuning rule (the rig's own: see the header)
  pid:
    # the default net stiffness |k_s| sags 264 um under the left bearing's 34 N, more
    # than the 0.1 mm clearance: the default PID lifted off and fell back onto the left
    # backup bearing at 3.9 ms. Three times |k_s| (kp = 4 |k_s|/k_i) sags 88 um.
    tuning: {stiffness_ratio: 3.0}
discretise:                    # ASSUMED DSP: 10 kHz, Tustin, one sample of delay
  rate_hz: 10000
  method: tustin
  delay_samples: 1
checks:
  sampled_stable: true
  speed_range_stable: true
  min_damping_ratio: 0.005
  iso_zone: B
  max_unbalance_amplitude_um: 50     # half the backup clearance
  # no max_current_a gate: the amplifier clips the control current at its 1 A swing
  # (the lift-off saturates it), so a 1 A gate could not fail
simulate:
  scenarios:
    # a 0.05 N s tap on the central disc
    - {name: impulse, type: impulse, at: 0.364, direction: x, impulse: 0.05, t_end: 0.05}
    # lift-off from the backup bearings under the weight (58.2 N)
    - {name: lift-off, type: lift_off, t_end: 0.1}
    # the G2.5 unbalance above, at the top speed
    - {name: unbalance, type: unbalance, at: 0.364, mass_eccentricity: 2.95e-5,
       speed_rpm: 4800, t_end: 0.05}
    # 1 um RMS sensor noise (7.9 mV at 7874 V/m), white per sample at 10 kHz
    - {name: noise, type: noise, rms: 0.0079, seed: 1, t_end: 0.05}
