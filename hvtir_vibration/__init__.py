"""HVTIR-line rigid-flexible coupled landing vibration.

Layout (data flows one way):

* ``model/``    config -> element list -> state space -> streaming predictions
* ``mpu6050/``  I2C driver, register-level emulator and sensor model -> samples
* ``compare/``  prediction + measurement -> error metrics
* ``replay/``   rosbag -> model + comparator -> report (an adapter at the edge)
* ``live/``     the nodes' logic without rclpy: parameters, stepping, pairing, health
* ``nodes/``    thin rclpy adapters over ``live/``; the only modules that import rclpy
"""

__version__ = "0.1.0"
