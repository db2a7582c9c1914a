"""Radiosity: B_i = E_i + ρ_i Σ_j F_ij B_j over the scene's surfaces cut into patches.

One concept per module: :mod:`.patches` (the mesh of patches, ρ and E per patch),
:mod:`.form_factors` (F_ij through Mitsuba's ray casts), :mod:`.lights` (the first
shot of delta lights), :mod:`.solve` (Jacobi, Gauss-Seidel, shooting) and
:mod:`.integrator` (the Mitsuba integrator ``radiosity`` that solves and displays).
"""
