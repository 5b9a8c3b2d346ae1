"""sketchwb's CAD side: the command line, the OpenCASCADE bridge and the FreeCAD workbench.

Importing this package imports neither FreeCAD nor OCP; each bridge module
imports its kernel itself.
"""

__version__ = "0.1.0"
