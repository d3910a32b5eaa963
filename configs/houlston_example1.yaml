# Houlston, Garvey & Popov, "Optimal controller designs for rotating machines -
# penalising the rate of change of control forcing", numerical example 1 (section 5):
# an undamped three-mass spring chain with forces on the first two masses.
name: houlston_example1
description: >
  Rate-penalised LQR (G_aug) against standard LQR (G_lqr) on the eq.-(7) cost,
  from q(0) = [1, -1, 0], qdot(0) = 0. Expected gains: the paper's section 5.
plant:
  second_order:          # M q'' + K q = F u
    M: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    K: [[2, -1, 0], [-1, 2, -1], [0, -1, 1]]
    F: [[1, 0], [0, 1], [0, 0]]
weights:
  Q: energy              # blockdiag(K, M): potential + kinetic energy
  R: 0.1                 # 0.1 I
  S: 100                 # 100 I, force-rate weight
controller:
  type: lqr_rate
  compare: [lqr]
simulate:
  initial: {q: [1, -1, 0], qdot: [0, 0, 0]}
  t_end: 60
  dt: 0.01
