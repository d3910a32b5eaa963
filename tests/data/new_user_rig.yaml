# A SYNTHETIC new-user rig (not from a paper): the rig a new user tried ambctl on (issue 11),
# with the README's recipe for a new rig applied ("A new rig: a stable sampled-data design
# on the first try"). 0.5 m x 20 mm steel shaft, a 2 kg steel disc in the middle, two AMBs
# (bias force 50 N at 1 A and a 0.4 mm gap: k_i = 200 N/A, k_s = -5e5 N/m), collocated
# sensors of 1e4 V/m, a 10 kHz DSP with one sample of computation delay.
# The user's first attempt had bandwidth_hz: 50, max_current_a: 1.0 and reduce.modes: 4:
# - the unstable rigid root of the negative stiffness is 195 Hz: bandwidth_hz 400 (2 x)
#   (ambctl warns below 2 x and says what to set);
# - 1 A per air gap only cancels k_s (|k_s| h0 / k_i = 1 A): max_current_a 3 (warned below 2 A);
# - the reduced model keeps every mode below 2 x roll_off_hz = 1000 Hz: the 4 rigid roots,
#   the 201 Hz and the 775 Hz bending modes (x and y): reduce.modes 8;
# - discretise.design_for_delay: auto (on for requirement weights): the synthesis sees the
#   DSP's (1 + 1/2)/10 kHz = 150 us of lag, 42 deg at the 775 Hz mode.
# tests/test_new_user_rig.py runs it (ambctl design: exit 0, the sampled loop on the full
# model stable) and, with discretise.design_for_delay: false, the failure naming the mode.
name: new_user_rig
rotor:
  beam: timoshenko
  planar: false
  shaft: [{length: 0.5, diameter: 0.020, elements: 50, material: steel}]
  discs: [{at: 0.25, diameter: 0.100, thickness: 0.032, material: steel}]
  bearings:
    - {name: A, at: 0.05, bias: {force: 50, gap: 0.4e-3, current: 1.0}}
    - {name: B, at: 0.45, bias: {force: 50, gap: 0.4e-3, current: 1.0}}
  sensors: [{name: A, at: 0.05, gain: 1.0e4}, {name: B, at: 0.45, gain: 1.0e4}]
  damping: {modal: 0.002}
  speed_rpm: 0
analysis: {speeds_rpm: [0]}
reduce: {method: modal, modes: 8}
weights: {bandwidth_hz: 400, sensitivity_peak: 2, max_current_a: 3.0, roll_off_hz: 500}
scaling: machine
controller: {type: hinf}
discretise: {rate_hz: 10000, method: tustin, delay_samples: 1, design_for_delay: auto}
output: {plots: false}
