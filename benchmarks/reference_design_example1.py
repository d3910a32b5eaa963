"""Reference for bench_cli: Houlston example 1 designed by hand with python-control.

The same work as ``ambctl design configs/houlston_example1.yaml``: both gains (LQR and
rate-penalised LQR), their exact eq.-(7) costs by Lyapunov equations, JSON out.
"""

import json
import sys

import control as ct
import numpy as np
import scipy.linalg as sla
import yaml

cfg = yaml.safe_load(open(sys.argv[1]))
so = cfg["plant"]["second_order"]
M, K, F = (np.array(so[k], float) for k in "MKF")
A = np.block([[np.zeros((3, 3)), np.eye(3)], [-np.linalg.solve(M, K), np.zeros((3, 3))]])
B = np.vstack([np.zeros((3, 2)), np.linalg.solve(M, F)])
Q, R, S = sla.block_diag(K, M), 0.1 * np.eye(2), 100 * np.eye(2)
Aa = np.block([[np.zeros((2, 8))], [B, A]])
Ba = np.vstack([np.eye(2), np.zeros((6, 2))])
Qa = sla.block_diag(R, Q)
x0 = np.r_[cfg["simulate"]["initial"]["q"], cfg["simulate"]["initial"]["qdot"]]

G_aug, _, _ = ct.lqr(Aa, Ba, Qa, S)
Acl = Aa - Ba @ G_aug
W = Qa + G_aug.T @ S @ G_aug
X = ct.lyap(Acl.T, (W + W.T) / 2)
xa0 = np.r_[0, 0, x0]
J_aug = 0.5 * xa0 @ X @ xa0

G, _, _ = ct.lqr(A, B, Q, R)
Acl = A - B @ G
T, V = np.vstack([-G, np.eye(6)]), -G @ Acl
W = T.T @ Qa @ T + V.T @ S @ V
X = ct.lyap(Acl.T, (W + W.T) / 2)
J_lqr = 0.5 * x0 @ X @ x0
json.dump({"G_aug": G_aug.tolist(), "J_aug": J_aug, "G_lqr": G.tolist(), "J_lqr": J_lqr},
          open(sys.argv[2], "w"))
