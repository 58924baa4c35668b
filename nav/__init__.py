"""FusionNav's navigation core: everything between a SensorFrame and a MotionCommand.

The seam (nav.types), the paper's equations one module each (kinematics, odometry, localization,
vfh, neural, steering, agpm), the steering methods (nav.methods) and the Navigator that runs them
once per control cycle. Pure numpy plus numba kernels (the `*_kernels.py` files); it imports
nothing else of FusionNav, and never Qt, serial ports, clocks or the simulator.
"""
