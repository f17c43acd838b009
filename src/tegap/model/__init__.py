"""TE physics as small pure-numpy functions (no skfem, meshio or matplotlib here).

`relaxation`, `elasticity`, `strain`, `meso`: the laws of MODEL.md §2.2–2.5; `material.MaterialModel` binds a
config `Material` and is what both solvers call; `steady`: the critical states of both solvers' starts; `analytic`: closed-form references (MODEL.md §4).
"""
