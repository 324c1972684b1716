"""Every node's parameters (name, type, default, range, meaning) and the settings they make, a module per node.

The rclpy layer declares exactly these (``nodes/runtime.declare``); the README's parameter
tables and ``config/params/*.yaml`` list the same names.  Each ``*_settings`` function
turns validated values into the frozen settings the node logic takes.
"""
