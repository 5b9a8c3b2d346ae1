# sketchwb: the workbench, registered when FreeCAD's GUI starts.
#
# FreeCAD executes this file with exec() in a namespace of its own: names
# defined at its top level are not visible inside the methods below, so each
# method imports what it needs.  Start-up stays cheap: the commands
# (freecad_sketchwb.gui.commands) are imported in Initialize, when the
# workbench is first activated; numpy, scipy and the core only when a command
# runs.
import FreeCADGui


class SketchwbWorkbench(FreeCADGui.Workbench):
    """Sketchwb: fit, smooth and inspect B-spline curves."""

    MenuText = "Sketchwb"
    ToolTip = "Turn rough curves into clean CAD curves: fit, smooth (live preview), curve info"

    def __init__(self):
        import os

        import freecad_sketchwb

        root = os.path.dirname(os.path.dirname(os.path.abspath(freecad_sketchwb.__file__)))
        self.__class__.Icon = os.path.join(root, "icons", "workbench.svg")

    def Initialize(self):
        from freecad_sketchwb.gui.commands import register_commands

        names = register_commands()
        self.appendToolbar("Sketchwb", names)
        self.appendMenu("Sketchwb", names)

    def ContextMenu(self, recipient):
        if recipient == "View":
            from freecad_sketchwb.gui.commands import COMMAND_NAMES

            self.appendContextMenu("Sketchwb", list(COMMAND_NAMES))

    def Activated(self):
        pass

    def Deactivated(self):
        pass

    def GetClassName(self):
        return "Gui::PythonWorkbench"


FreeCADGui.addWorkbench(SketchwbWorkbench())
