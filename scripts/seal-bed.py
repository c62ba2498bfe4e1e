#!/usr/bin/env python3
"""The pressure drop of a seal as a fixed bed, written apart from fracseal's Rust (issue 17, point 6).

A seal in the paper's wedge is a packed bed of porosity eps over a zone x0..x1; the flow Q through
it gives the superficial velocity U(x) = Q / (w(x) H). Integrated along the zone:
- Di Felice (1994), the drag law of the paper and of fracseal: grad p = (1 - eps) / V_p K(u) u / eps,
  u = U / eps, K = (pi/8) mu d (0.63 sqrt(Re_p) + 4.8)^2 eps^(1 - chi), Re_p = eps rho d u / mu;
- Ergun (1952), the law of the paper's own bed check (its Fig. 4):
  grad p = 150 mu (1-eps)^2 U / (eps^3 d^2) + 1.75 rho (1-eps) U^2 / (eps^3 d).

The inputs are the final states of the runs in studies/README.md "The paper's fracture" (zone, porosity,
final flow, measured pressure difference). The second part asks which zone, under the same law,
gives the paper's stable pressure differences from the paper's porosity and outlet flow.

    python3 scripts/seal-bed.py
"""
import math

D, RHO, H, L = 0.33e-3, 1700.0, 0.0254, 0.1  # particle diameter, fluid density, height, length


def aperture(x):
    return 1.0e-3 + (0.34e-3 - 1.0e-3) * min(max(x, 0.0), L) / L


def di_felice(eps, mu, big_u):
    u = big_u / eps
    re = eps * RHO * D * u / mu
    chi = 3.7 - 0.65 * math.exp(-0.5 * (1.5 - math.log10(re)) ** 2)
    k = math.pi / 8 * mu * D * (0.63 * math.sqrt(re) + 4.8) ** 2 * eps ** (1 - chi)
    return (1 - eps) / (math.pi / 6 * D**3) * k * u / eps, re


def ergun(eps, mu, big_u):
    return (150 * mu * (1 - eps) ** 2 / (eps**3 * D * D) * big_u
            + 1.75 * RHO * (1 - eps) / (eps**3 * D) * big_u**2), None


def bed(x0, x1, eps, mu, q, law, n=400):
    dx = (x1 - x0) / n
    total, res = 0.0, []
    for i in range(n):
        g, re = law(eps, mu, q / (aperture(x0 + (i + 0.5) * dx) * H))
        total += g * dx
        res.append(re)
    return total, res


def zone_for(dp, eps, mu, q, law, from_inlet):
    """Length of the zone that gives dp: ending at the 2 d aperture (51.5 mm), or from the inlet."""
    lo, hi = (0.0, 51.5e-3) if not from_inlet else (0.0, L)
    for _ in range(60):
        m = 0.5 * (lo + hi)
        p = bed(0.0, m, eps, mu, q, law)[0] if from_inlet else bed(m, 51.5e-3, eps, mu, q, law)[0]
        if (p > dp) != from_inlet:
            lo = m
        else:
            hi = m
    return m


RUNS = [  # label, zone (m), porosity, viscosity (Pa s), final flow (m3/s), measured dp (Pa)
    ("0.1 mPa s, seed 1, 3.00 volumes", 10.5e-3, 52.1e-3, 0.496, 1e-4, 2.54e-5, 1.66e6),
    ("0.1 mPa s, seed 1, 3.63 volumes", 0.3e-3, 51.5e-3, 0.491, 1e-4, 1.203e-5, 0.463e6),
    ("10 mPa s, seed 2, 3.00 volumes", 11.2e-3, 51.5e-3, 0.497, 1e-2, 2.57e-5, 3.35e6),
    ("10 mPa s, seed 1, 5.27 volumes", 0.0, 51.5e-3, 0.493, 1e-2, 1.22e-5, 1.306e6),
    ("150 mPa s, seed 1 auto, 3.00 volumes", 18.5e-3, 59.0e-3, 0.503, 0.15, 2.44e-5, 21.2e6),
]

print("fracseal's seals: measured against the bed laws")
for label, x0, x1, eps, mu, q, dp in RUNS:
    p_df, re = bed(x0, x1, eps, mu, q, di_felice)
    p_er, _ = bed(x0, x1, eps, mu, q, ergun)
    print(f"  {label}: measured {dp / 1e6:.3f} MPa; Di Felice {p_df / 1e6:.3f} MPa "
          f"(measured / Di Felice {dp / p_df:.2f}; Re_p {min(re):.0f}-{max(re):.0f}); "
          f"Ergun {p_er / 1e6:.3f} MPa (Di Felice / Ergun {p_df / p_er:.2f})")

print("the paper's stable pressure differences from its porosity and outlet flow")
for mu, eps, q, dp in [(1e-4, 0.475, 1.16e-5, 0.17e6)]:
    for name, law in (("Di Felice", di_felice), ("Ergun", ergun)):
        full = bed(0.0, 51.5e-3, eps, mu, q, law)[0]
        x0 = zone_for(dp, eps, mu, q, law, from_inlet=False)
        x1 = zone_for(dp, eps, mu, q, law, from_inlet=True)
        print(f"  {mu * 1e3:g} mPa s, porosity {eps}, {q:.3g} m3/s, {dp / 1e6:.2f} MPa, {name}: "
              f"the zone 0-51.5 mm gives {full / 1e6:.3f} MPa; {dp / 1e6:.2f} MPa is a zone of "
              f"{(51.5e-3 - x0) * 1e3:.1f} mm ending at 51.5 mm, or 0-{x1 * 1e3:.1f} mm from the inlet")
for name, law in (("Di Felice", di_felice), ("Ergun", ergun)):
    p = bed(18.5e-3, 59.0e-3, 0.461, 0.15, 2.50e-5, law)[0]
    print(f"  150 mPa s at fracseal's zone 18.5-59.0 mm with the paper's porosity 0.461 and "
          f"outlet flow 2.50e-5 m3/s, {name}: {p / 1e6:.1f} MPa (the paper: 33 MPa)")
