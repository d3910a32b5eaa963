"""Element matrices: Timoshenko/Rayleigh/Euler-Bernoulli shaft elements and rigid discs.

Sign convention (each bending plane uses the same planar element): per node the DOFs
are [x, y, tx, ty] with tx = dx/dz and ty = dy/dz, z along the shaft from the left end,
the spin Ω [rad/s] positive counter-clockwise seen from +z (the right-hand rule about z).
A planar model keeps [x, tx]. A rigid disc then obeys

    m x'' = f_x,   Id tx'' + Ip Ω ty' = M_tx,   Id ty'' - Ip Ω tx' = M_ty,

so forward whirl (the orbit turning with the spin) stiffens with speed. The gyroscopic
matrix G (of M q'' + (C + Ω G) q' + K q = f) is skew-symmetric.

References
----------
.. [1] H. D. Nelson, "A finite rotating shaft element using Timoshenko beam theory",
   J. Mech. Design 102 (1980) 793-803.
.. [2] M. I. Friswell, J. E. T. Penny, S. D. Garvey, A. W. Lees, Dynamics of Rotating
   Machines, Cambridge University Press, 2010, section 5.4 (the matrices used here).
.. [3] G. R. Cowper, "The shear coefficient in Timoshenko's beam theory", J. Appl.
   Mech. 33 (1966) 335-340 (hollow circular section).
"""

from __future__ import annotations

import math

import numpy as np

BEAM_THEORIES = ("timoshenko", "rayleigh", "euler_bernoulli")


def cowper_shear_coefficient(nu: float, diameter: float, bore: float = 0.0) -> float:
    """Cowper's shear coefficient of a hollow circular section.

    Parameters
    ----------
    nu : float
        Poisson's ratio [-].
    diameter : float
        Outer diameter [m].
    bore : float, optional
        Inner diameter [m].

    Returns
    -------
    float
        κ = 6(1+ν)(1+m²)² / ((7+6ν)(1+m²)² + (20+12ν)m²), m = bore/diameter.
    """
    m2 = (bore / diameter) ** 2
    return 6 * (1 + nu) * (1 + m2) ** 2 / ((7 + 6 * nu) * (1 + m2) ** 2 + (20 + 12 * nu) * m2)


def section_properties(diameter: float, bore: float = 0.0) -> tuple[float, float]:
    """Area [m²] and second moment of area [m⁴] of a hollow circular section.

    Parameters
    ----------
    diameter : float
        Outer diameter [m].
    bore : float, optional
        Inner diameter [m].

    Returns
    -------
    tuple of float
        A = π(D² - d²)/4 and I = π(D⁴ - d⁴)/64.
    """
    return (math.pi / 4 * (diameter ** 2 - bore ** 2),
            math.pi / 64 * (diameter ** 4 - bore ** 4))


def planar_beam(length: float, diameter: float, bore: float, E: float, rho: float, nu: float,
                *, theory: str = "timoshenko", shear_coefficient: float | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Planar shaft element on DOFs [x1, t1, x2, t2] (t = dx/dz).

    Parameters
    ----------
    length, diameter, bore : float
        Element length, outer and inner diameter [m].
    E : float
        Young's modulus [Pa].
    rho : float
        Density [kg/m³]; 0 gives a massless element (stiffness only).
    nu : float
        Poisson's ratio [-].
    theory : str
        ``timoshenko`` (shear and rotary inertia), ``rayleigh`` (rotary inertia) or
        ``euler_bernoulli`` (neither).
    shear_coefficient : float, optional
        κ; Cowper's value for the section when omitted.

    Returns
    -------
    tuple of (4, 4) ndarray
        Stiffness K [N/m], mass M [kg] (translational plus rotary) and the rotary-inertia
        part Mr [kg] alone, from which the gyroscopic matrix is 2 Mr.
    """
    if theory not in BEAM_THEORIES:
        raise ValueError(f"unknown beam theory {theory!r}; valid: {', '.join(BEAM_THEORIES)}")
    L = length
    A, I = section_properties(diameter, bore)
    if theory == "timoshenko":
        kappa = shear_coefficient or cowper_shear_coefficient(nu, diameter, bore)
        G = E / (2 * (1 + nu))
        phi = 12 * E * I / (kappa * G * A * L ** 2)
    else:
        phi = 0.0
    k = E * I / ((1 + phi) * L ** 3)
    K = k * np.array([[12, 6 * L, -12, 6 * L],
                      [6 * L, (4 + phi) * L ** 2, -6 * L, (2 - phi) * L ** 2],
                      [-12, -6 * L, 12, -6 * L],
                      [6 * L, (2 - phi) * L ** 2, -6 * L, (4 + phi) * L ** 2]])
    m1 = 312 + 588 * phi + 280 * phi ** 2
    m2 = 44 + 77 * phi + 35 * phi ** 2
    m3 = 108 + 252 * phi + 140 * phi ** 2
    m4 = 26 + 63 * phi + 35 * phi ** 2
    m5 = 8 + 14 * phi + 7 * phi ** 2
    m6 = 6 + 14 * phi + 7 * phi ** 2
    Mt = rho * A * L / (840 * (1 + phi) ** 2) * np.array(
        [[m1, m2 * L, m3, -m4 * L],
         [m2 * L, m5 * L ** 2, m4 * L, -m6 * L ** 2],
         [m3, m4 * L, m1, -m2 * L],
         [-m4 * L, -m6 * L ** 2, -m2 * L, m5 * L ** 2]])
    if theory == "euler_bernoulli":
        Mr = np.zeros((4, 4))
    else:
        m7, m8 = 36.0, 3 - 15 * phi
        m9, m10 = 4 + 5 * phi + 10 * phi ** 2, 1 + 5 * phi - 5 * phi ** 2
        Mr = rho * I / (30 * (1 + phi) ** 2 * L) * np.array(
            [[m7, m8 * L, -m7, m8 * L],
             [m8 * L, m9 * L ** 2, -m8 * L, -m10 * L ** 2],
             [-m7, -m8 * L, m7, -m8 * L],
             [m8 * L, -m10 * L ** 2, -m8 * L, m9 * L ** 2]])
    return K, Mt + Mr, Mr


def disc_inertia(diameter: float, bore: float, thickness: float, rho: float
                 ) -> tuple[float, float, float]:
    """Mass and inertias of a uniform annular disc.

    Parameters
    ----------
    diameter, bore, thickness : float
        Outer diameter, inner diameter and axial thickness [m].
    rho : float
        Density [kg/m³].

    Returns
    -------
    tuple of float
        m [kg], Ip = m(D² + d²)/8 and Id = Ip/2 + m t²/12 [kg m²].
    """
    m = rho * math.pi / 4 * (diameter ** 2 - bore ** 2) * thickness
    Ip = m * (diameter ** 2 + bore ** 2) / 8
    return m, Ip, Ip / 2 + m * thickness ** 2 / 12
