"""FusionNav's robot link: the wire-protocol codec (protocol), the serial transport (link), the
robot session that runs the Navigator on each received frame (session), recordings, and the
robot emulator that speaks the protocol on a pty or TCP port.

It may import nav (and sim, for the emulator only); never Qt or app.
"""
