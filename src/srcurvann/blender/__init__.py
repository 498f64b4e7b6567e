"""srcurvann's Blender add-on (Blender 4.2 and later, the extension format).

Built into an installable zip by ``make blender-addon`` (``python -m srcurvann.blender.build``);
in Blender: Edit > Preferences > Get Extensions > Install from Disk. The add-on drives the
``srcurvann`` command out of process (:mod:`.engine`, numpy only) and merges its repair into the
active object (:mod:`.ui`, Blender's side). This package imports ``bpy`` only when Blender
registers it, so the rest of srcurvann never needs Blender.
"""


def register():
    from . import ui

    ui.register()


def unregister():
    from . import ui

    ui.unregister()
