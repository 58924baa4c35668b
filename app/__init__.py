"""FusionNav's desktop workbench (PySide6 + pyqtgraph): the map editor, run control, the live
panels, the timeline and the robot connection.

The top of the import graph: it may import nav, sim and hardware; nothing imports app. One
SessionController owns the session and re-emits each step as typed signals the panels bind to.
"""
