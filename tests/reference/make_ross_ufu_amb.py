"""ROSS's natural frequencies of the UFU magnetic-bearing test rig rotor, stored for
tests/test_rig_ufu_amb.py (which builds the same rotor from configs/ufu_amb_rig.yaml).

The rotor is the test rig of the Federal University of Uberlândia (UFU, LMEst) as modelled
in ROSS (petrobras/ross, ``ross/bearings/magnetic/amb_models.py``,
``rotor_example_amb_complex_controllers``; its sibling ``rotor_amb_example`` in
``ross/rotor_assembly.py`` cites the model's source, the UFU master's thesis
doi:10.14393/ufu.di.2015.186). ``DATA`` below restates that model's numbers (node
positions rounded to 0.1 mm as ROSS rounds them, element diameters, the central disc and
the rotor laminations, the bearing nodes); they are typed here, not imported, so that the
test compares the shipped config with an independent FE code on the same data.

ROSS is not a dependency of ambctl; run this in a separate virtual environment that has it
(ROSS 2.3 needs plotly < 6):

    python -m venv /tmp/ross && /tmp/ross/bin/pip install ross-rotordynamics "plotly<6"
    /tmp/ross/bin/python tests/reference/make_ross_ufu_amb.py

It writes tests/reference/ross_ufu_amb.json: the data, and from ROSS's assembled M and K
(Timoshenko elements with Cowper's shear coefficient, rotary inertia; speed 0) the
lateral natural frequencies [Hz] of the free-free rotor and of the rotor on two isotropic
springs ``support_k`` [N/m] at the bearing nodes, each plane's once (x and y are
identical at standstill). The eigenproblem is solved here with scipy's ``eigh`` on ROSS's
matrices restricted to the lateral DOFs (x, y, and the two tilts), so that no eigensolver
setting of ROSS (its sparse ARPACK call, the number of modes) enters.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

# Node positions [m] of ROSS's model, before its rounding to 4 decimals.
_NODES = [
    0.0, 0.012, 0.032, 0.052, 0.072, 0.092, 0.112, 0.1208, 0.12724, 0.13475, 0.14049,
    0.14689, 0.15299, 0.15917, 0.16535, 0.18035, 0.1905, 0.2063, 0.2221, 0.2379, 0.2537,
    0.2695, 0.2853, 0.3011, 0.3169, 0.3243, 0.3363, 0.358, 0.364, 0.3705, 0.3825, 0.3986,
    0.4147, 0.4308, 0.4469, 0.463, 0.4791, 0.4952, 0.5113, 0.5274, 0.5356, 0.5457,
    0.5607, 0.5669, 0.5731, 0.5792, 0.5856, 0.5913, 0.5989, 0.6053, 0.6141, 0.6341,
    0.6461,
]
# Outer diameter [mm] of each of the 52 elements: (first element, last element, diameter).
_DIAMETERS_MM = [(0, 0, 6.35), (1, 4, 32.0), (5, 13, 34.8), (14, 15, 49.9),
                 (16, 26, 19.05), (27, 28, 54.0), (29, 39, 19.05), (40, 41, 49.9),
                 (42, 50, 34.8), (51, 51, 6.35)]


def _diameters() -> list[float]:
    d = [0.0] * (len(_NODES) - 1)
    for first, last, mm in _DIAMETERS_MM:
        for i in range(first, last + 1):
            d[i] = mm * 1e-3
    return d


DATA = {
    "nodes": [round(z, 4) for z in _NODES],
    "diameters": _diameters(),
    "shaft_material": {"E": 1.9e11, "rho": 7850.0, "nu": 0.30},
    "lamination_material": {"E": 2.0e11, "rho": 7700.0, "nu": 0.31},
    # central disc: three rings on the 54 mm hub, steel
    "discs": [{"node": n, "width": w, "bore": 0.054, "diameter": 0.120, "material": "shaft"}
              for n, w in zip([27, 28, 29], [0.004, 0.007, 0.014])]
    # rotor laminations of the two bearings (M12 electrical steel)
    + [{"node": n, "width": w, "bore": 0.0348, "diameter": 0.0498, "material": "lamination"}
       for n, w in zip([6, 7, 8, 9, 10, 11, 12, 13, 43, 44, 45, 46, 47, 48, 49, 50],
                       [0.0088, 0.0064, 0.0075, 0.0057, 0.0064, 0.0061, 0.0062, 0.0062,
                        0.0062, 0.0062, 0.0061, 0.0064, 0.0057, 0.0075, 0.0064, 0.0088])],
    "bearing_nodes": [12, 43],
    "support_k": 1.0e6,
    "n_frequencies": 8,
}


def _lateral(rotor, matrix: np.ndarray) -> np.ndarray:
    nd = rotor.number_dof                       # 6: x, y, z, alpha (about x), beta, theta
    idx = [i for i in range(matrix.shape[0]) if i % nd in (0, 1, 3, 4)]
    return matrix[np.ix_(idx, idx)]


def _frequencies(rotor, K: np.ndarray, skip: int) -> list[float]:
    import scipy.linalg as sla

    M = _lateral(rotor, rotor.M(0))
    w2 = sla.eigh(_lateral(rotor, K), M, eigvals_only=True)
    f = np.sqrt(np.clip(w2, 0.0, None)) / (2 * np.pi)
    f = f[skip:]                                # the free-free rigid-body modes
    one_plane = f[::2]                          # x and y planes, pairwise equal
    if not np.allclose(f[0::2][:len(f[1::2])], f[1::2], rtol=1e-9):
        raise RuntimeError("x and y frequencies differ at standstill")
    return [float(v) for v in one_plane[:DATA["n_frequencies"]]]


def main() -> None:
    import ross as rs

    mats = {"shaft": rs.Material(name="ufu_steel", rho=7850.0, E=1.9e11, Poisson=0.30),
            "lamination": rs.Material(name="ufu_m12", rho=7700.0, E=2.0e11, Poisson=0.31)}
    nodes = DATA["nodes"]
    shaft = [rs.ShaftElement(L=nodes[i + 1] - nodes[i], idl=0.0, odl=d,
                             material=mats["shaft"], n=i, shear_effects=True,
                             rotary_inertia=True, gyroscopic=True,
                             shear_method_calc="cowper")
             for i, d in enumerate(DATA["diameters"])]
    discs = [rs.DiskElement.from_geometry(n=c["node"], material=mats[c["material"]],
                                          width=c["width"], i_d=c["bore"], o_d=c["diameter"])
             for c in DATA["discs"]]
    k = DATA["support_k"]
    springs = [rs.BearingElement(n=n, kxx=k, kyy=k, cxx=0.0) for n in DATA["bearing_nodes"]]
    free = rs.Rotor(shaft, discs, [])
    supported = rs.Rotor(shaft, discs, springs)
    out = {
        "source": "ROSS " + rs.__version__ + ", model of petrobras/ross "
                  "ross/bearings/magnetic/amb_models.py rotor_example_amb_complex_controllers "
                  "(UFU test rig, doi:10.14393/ufu.di.2015.186)",
        "data": DATA,
        "mass_kg": float(free.m),
        "free_free_hz": _frequencies(free, free.K(0), skip=4),
        "on_springs_hz": _frequencies(supported, supported.K(0), skip=0),
    }
    path = Path(__file__).with_name("ross_ufu_amb.json")
    path.write_text(json.dumps(out, indent=1) + "\n")
    print(json.dumps({k: out[k] for k in ("mass_kg", "free_free_hz", "on_springs_hz")},
                     indent=1))


if __name__ == "__main__":
    main()
