"""Which packages a wheel holds (the rest of the metadata is in pyproject.toml).

Every package under ``freecad_sketchwb/`` is found, so a new sub-package cannot be
left out; the ``core/`` folder is shipped as the package ``sketchwb_core`` (its
unique import name: see ``sketchwb_core.py``), never as a top-level ``core``,
which other distributions install too.
"""

from setuptools import find_packages, setup

setup(
    packages=find_packages(include=["freecad_sketchwb", "freecad_sketchwb.*"])
    + ["sketchwb_core"]
    + [f"sketchwb_core.{p}" for p in find_packages("core")],
    package_dir={"sketchwb_core": "core"},
)
