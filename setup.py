"""Build of the one compiled part: the sparse LDL^T that IPOPT loads for its KKT systems (planner/linsolve/_kkt.c,
planner/linsolve/_kkt_order.c).

Everything else is in pyproject.toml. The extension is optional: where it does not build (no C compiler),
the install still succeeds and IPOPT uses MUMPS (:mod:`planner.linsolve.kkt`).
"""

from setuptools import Extension, setup

setup(ext_modules=[Extension("planner.linsolve._kkt", ["planner/linsolve/_kkt.c", "planner/linsolve/_kkt_order.c"],
                             depends=["planner/linsolve/_kkt.h"], optional=True, extra_compile_args=["-O2"],
                             libraries=["m"])])
