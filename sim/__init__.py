"""FusionNav's simulator: scenario files and ROS maps, the world, the simulated robot and its
sensors, the fixed-step engine, run metrics, batches and the `fusionnav` command line.

It may import nav (the simulated robot speaks the same seam as a real one); never Qt, hardware
or app.
"""
